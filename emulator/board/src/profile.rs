//! The per-instruction profile of a timed run: for every PC executed, how often, the stall
//! cycles spent before it issued (by reason), the stall cycles later instructions spent
//! waiting on its result, and its source line and function (from the assembler's line table
//! or the program's DWARF); and the same summed by source line and by function.

use crate::machine::Machine;
use machrt_core::trace::instruction_text;
use machrt_timing::engine::{PcStat, REASONS};
use serde_json::{Value, json};

/// One executed instruction.
#[derive(Clone, Debug)]
pub struct PcEntry {
    pub pc: u32,
    pub text: String,
    pub source: Option<(String, u32)>,
    /// The function it belongs to (C: the innermost inlined one; assembly: its label).
    pub function: Option<String>,
    pub stat: PcStat,
}

impl PcEntry {
    /// Stall cycles before this instruction, all reasons.
    pub fn stall_cycles(&self) -> u64 {
        self.stat.stalls.iter().sum()
    }

    /// Issue cycles / (issue cycles + stall cycles before it): 1 = never waited.
    pub fn issue_rate(&self) -> f64 {
        let e = self.stat.executions as f64;
        e / (e + self.stall_cycles() as f64).max(1.0)
    }
}

pub struct Profile {
    pub entries: Vec<PcEntry>,
    /// Stall cycles before all executed instructions (shares are of this, also when
    /// `entries` has been cut to the top few).
    pub total_stall_cycles: u64,
    pub cycles: u64,
    pub threads: u32,
    pub instructions: u64,
}

impl Profile {
    /// Merges every chip's counts (`None` for a functional run, or with `timing.profile` off).
    pub fn collect(m: &Machine) -> Option<Profile> {
        let timings: Vec<_> = m.chips.iter().filter_map(|c| c.timing.as_ref()).collect();
        let first = timings.first()?;
        if !first.p.profile {
            return None;
        }
        let base = first.code_base;
        let mut merged = vec![PcStat::default(); first.profile.len()];
        for t in &timings {
            for (a, b) in merged.iter_mut().zip(&t.profile) {
                a.executions += b.executions;
                a.blamed += b.blamed;
                for k in 0..a.stalls.len() {
                    a.stalls[k] += b.stalls[k];
                }
            }
        }
        let cycles = timings.iter().map(|t| t.finish_cycle().get()).max().unwrap_or(0);
        let mut entries = Vec::new();
        for (i, s) in merged.iter().enumerate() {
            if s.executions == 0 {
                continue;
            }
            let pc = base + 4 * i as u32;
            let line = machrt_core::elf::Program::source_of(&m.lines, pc);
            let source = line.map(|l| (l.file.clone(), l.line));
            let function = line.and_then(|l| l.function.clone());
            let text = instruction_text(&m.mem, pc);
            let text = text.split_once(": ").map_or(text.clone(), |(_, t)| t.to_string());
            entries.push(PcEntry { pc, text, source, function, stat: *s });
        }
        let instructions = entries.iter().map(|e| e.stat.executions).sum();
        let total_stall_cycles = entries.iter().map(PcEntry::stall_cycles).sum();
        Some(Profile { entries, total_stall_cycles, cycles, threads: m.config.threads(), instructions })
    }

    /// The annotated listing: one line per executed instruction in address order.
    pub fn listing(&self) -> String {
        let total_stall = self.total_stall_cycles.max(1);
        let mut s = format!(
            "# {} instructions on {} threads in {} cycles\n# {:<24} {:>10}  {:<36} {:>12} {:>6} {:>7} {:>12}  stalls before it: {}\n",
            self.instructions,
            self.threads,
            self.cycles,
            "source",
            "pc",
            "instruction",
            "executions",
            "issue",
            "stall%",
            "blamed",
            REASONS.map(|r| r.name()).join(" / ")
        );
        for e in &self.entries {
            let src = e.source.as_ref().map_or("?".to_string(), |(f, l)| format!("{f}:{l}"));
            let src = if src.len() > 24 { format!("...{}", &src[src.len() - 21..]) } else { src };
            let reasons: Vec<String> = e.stat.stalls.iter().map(u64::to_string).collect();
            s.push_str(&format!(
                "  {:<24} {:#010x}  {:<36} {:>12} {:>6.3} {:>6.2}% {:>12}  {}\n",
                src,
                e.pc,
                e.text,
                e.stat.executions,
                e.issue_rate(),
                100.0 * e.stall_cycles() as f64 / total_stall as f64,
                e.stat.blamed,
                reasons.join(" / ")
            ));
        }
        s
    }

    /// The same as JSON.
    pub fn json(&self) -> Value {
        let rows: Vec<Value> = self
            .entries
            .iter()
            .map(|e| {
                let mut stalls = serde_json::Map::new();
                for r in REASONS {
                    stalls.insert(r.name().into(), json!(e.stat.stalls[r as usize]));
                }
                json!({
                    "pc": format!("{:#010x}", e.pc),
                    "file": e.source.as_ref().map(|s| s.0.clone()),
                    "line": e.source.as_ref().map(|s| s.1),
                    "instruction": e.text,
                    "executions": e.stat.executions,
                    "issue_rate": e.issue_rate(),
                    "stall_cycles": stalls,
                    "blamed_cycles": e.stat.blamed,
                })
            })
            .collect();
        let groups = |by: By| -> Vec<Value> {
            self.groups(by)
                .iter()
                .map(|g| {
                    json!({ "name": g.name, "instructions": g.pcs, "executions": g.executions,
                        "issue_rate": g.issue_rate(), "stall_cycles": g.stall_cycles, "blamed_cycles": g.blamed })
                })
                .collect()
        };
        json!({ "cycles": self.cycles, "threads": self.threads, "instructions": self.instructions, "pcs": rows,
            "lines": groups(By::Line), "functions": groups(By::Function) })
    }

    /// The entries summed by source line or by function, the most stalled first (instructions
    /// with no source or function are one group, `?`).
    pub fn groups(&self, by: By) -> Vec<Group> {
        let mut out: Vec<Group> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for e in &self.entries {
            let name = match by {
                By::Line => e.source.as_ref().map(|(f, l)| format!("{f}:{l}")),
                By::Function => e.function.clone(),
            }
            .unwrap_or_else(|| "?".into());
            let i = *index.entry(name.clone()).or_insert_with(|| {
                out.push(Group { name, ..Group::default() });
                out.len() - 1
            });
            let g = &mut out[i];
            g.pcs += 1;
            g.executions += e.stat.executions;
            g.stall_cycles += e.stall_cycles();
            g.blamed += e.stat.blamed;
        }
        out.sort_by(|a, b| b.stall_cycles.cmp(&a.stall_cycles).then(b.executions.cmp(&a.executions)));
        out
    }

    /// The groups as a table: the `top` most stalled (0: all).
    pub fn group_listing(&self, by: By, top: usize) -> String {
        let total_stall = self.total_stall_cycles.max(1);
        let title = match by {
            By::Line => "source line",
            By::Function => "function",
        };
        let mut s = format!(
            "# by {title}\n# {:<40} {:>6} {:>14} {:>6} {:>7} {:>12}\n",
            title, "instrs", "executions", "issue", "stall%", "blamed"
        );
        let groups = self.groups(by);
        let n = if top == 0 { groups.len() } else { top.min(groups.len()) };
        for g in &groups[..n] {
            let name = if g.name.len() > 40 { format!("...{}", &g.name[g.name.len() - 37..]) } else { g.name.clone() };
            s.push_str(&format!(
                "  {:<40} {:>6} {:>14} {:>6.3} {:>6.2}% {:>12}\n",
                name,
                g.pcs,
                g.executions,
                g.issue_rate(),
                100.0 * g.stall_cycles as f64 / total_stall as f64,
                g.blamed
            ));
        }
        s
    }
}

/// What [`Profile::groups`] sums by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum By {
    Line,
    Function,
}

/// The executed instructions of one source line or function, summed.
#[derive(Clone, Debug, Default)]
pub struct Group {
    pub name: String,
    /// Distinct instructions (PCs).
    pub pcs: u64,
    pub executions: u64,
    pub stall_cycles: u64,
    pub blamed: u64,
}

impl Group {
    /// Issue cycles / (issue cycles + stall cycles before them).
    pub fn issue_rate(&self) -> f64 {
        let e = self.executions as f64;
        e / (e + self.stall_cycles as f64).max(1.0)
    }
}
