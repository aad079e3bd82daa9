//! Instruction immediates: each resolved to a value, checked against its field, or turned into
//! the relocation the linker will resolve.

use super::*;

impl Asm {
    /// Resolves an instruction's immediate to a value or a relocation; returns the encoded word.
    pub(super) fn encode_inst(&mut self, mi: &MachInst, section: usize, offset: u64) -> Result<u32, Diagnostic> {
        let mut imm = match mi.word {
            Word::Inst(inst) => inst.imm,
            Word::Raw(..) => 0,
        };
        if let Some((usage, expr)) = &mi.imm {
            let span = expr.span().clone();
            let dot = (section, offset);
            let range_err = |v: i64, lo: i64, hi: i64, extra: &str| {
                Diagnostic::error(&span, format!("immediate {v} is out of range: allowed {lo}..={hi}{extra}"))
            };
            let local_offset = |this: &Self, sym: usize, add: i64| -> Option<i64> {
                match this.symbols[sym].def {
                    Def::Label { section: s, offset: o }
                        if s == section && this.symbols[sym].bind != Some(Binding::Weak) =>
                    {
                        Some(o as i64 + add - offset as i64)
                    }
                    _ => None,
                }
            };
            match (usage, expr.reloc_op()) {
                (ImmUse::I | ImmUse::S, Some(op)) => {
                    let Expr::Reloc(_, inner, _) = expr else { unreachable!("reloc_op implies Reloc") };
                    let store = *usage == ImmUse::S;
                    match (op, self.eval(inner, dot, 0)?) {
                        (RelocOp::Lo, Val::Abs(v)) => imm = ((v as i32) << 20) >> 20,
                        (RelocOp::Lo, Val::Rel { sym, add }) => self.reloc(
                            section,
                            offset,
                            if store { R_RISCV_LO12_S } else { R_RISCV_LO12_I },
                            Some((sym, add)),
                        ),
                        (RelocOp::PcrelLo, Val::Rel { sym, add }) => self.reloc(
                            section,
                            offset,
                            if store { R_RISCV_PCREL_LO12_S } else { R_RISCV_PCREL_LO12_I },
                            Some((sym, add)),
                        ),
                        (RelocOp::PcrelLo, Val::Abs(_)) => {
                            return Err(Diagnostic::error(
                                &span,
                                "`%pcrel_lo` takes the label of the matching `auipc`",
                            ));
                        }
                        (RelocOp::Hi | RelocOp::PcrelHi, _) => {
                            return Err(Diagnostic::error(
                                &span,
                                format!(
                                    "`{}` gives a 20-bit value; a 12-bit immediate takes `%lo` or `%pcrel_lo`",
                                    op.name()
                                ),
                            ));
                        }
                    }
                }
                (ImmUse::U, Some(op)) => {
                    let Expr::Reloc(_, inner, _) = expr else { unreachable!("reloc_op implies Reloc") };
                    match (op, self.eval(inner, dot, 0)?) {
                        (RelocOp::Hi, Val::Abs(v)) => {
                            imm = ((v as i32).wrapping_add(0x800) as u32 & 0xffff_f000) as i32
                        }
                        (RelocOp::Hi, Val::Rel { sym, add }) => {
                            self.reloc(section, offset, R_RISCV_HI20, Some((sym, add)))
                        }
                        (RelocOp::PcrelHi, Val::Rel { sym, add }) => {
                            self.reloc(section, offset, R_RISCV_PCREL_HI20, Some((sym, add)))
                        }
                        (RelocOp::PcrelHi, Val::Abs(v)) => {
                            self.reloc(section, offset, R_RISCV_PCREL_HI20, None);
                            if let Some(r) = self.sections[section].relocs.last_mut() {
                                r.addend = v;
                            }
                        }
                        (RelocOp::Lo | RelocOp::PcrelLo, _) => {
                            return Err(Diagnostic::error(
                                &span,
                                format!(
                                    "`{}` gives a 12-bit value; a 20-bit immediate takes `%hi` or `%pcrel_hi`",
                                    op.name()
                                ),
                            ));
                        }
                    }
                }
                (_, Some(op)) => {
                    return Err(Diagnostic::error(&span, format!("`{}` is not allowed in this operand", op.name())));
                }
                (ImmUse::I | ImmUse::S, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (-2048..=2047).contains(&v) => imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, -2048, 2047, "")),
                    Val::Rel { .. } => {
                        return Err(Diagnostic::error(&span, "a symbol address does not fit a 12-bit immediate")
                            .with_help("write %lo(symbol) after a %hi, or %pcrel_lo(label) after an auipc"));
                    }
                },
                (ImmUse::U, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=0xfffff).contains(&v) => imm = (v << 12) as u32 as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 0xfffff, "")),
                    Val::Rel { .. } => {
                        return Err(Diagnostic::error(&span, "a symbol address does not fit a 20-bit immediate")
                            .with_help("write %hi(symbol) or %pcrel_hi(symbol)"));
                    }
                },
                (ImmUse::Shamt, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=31).contains(&v) => imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 31, "")),
                    Val::Rel { .. } => return Err(Diagnostic::error(&span, "a shift amount must be a constant")),
                },
                (ImmUse::Csr, None) => match self.eval(expr, dot, 0)? {
                    Val::Abs(v) if (0..=4095).contains(&v) => imm = v as i32,
                    Val::Abs(v) => return Err(range_err(v, 0, 4095, "")),
                    Val::Rel { .. } => return Err(Diagnostic::error(&span, "a CSR number must be a constant")),
                },
                (ImmUse::Zimm, None) => unreachable!("Zimm operands are folded by the parser"),
                (ImmUse::B | ImmUse::J, None) => {
                    let (lo, hi, rtype) = if *usage == ImmUse::B {
                        (-4096, 4094, R_RISCV_BRANCH)
                    } else {
                        (-(1 << 20), (1 << 20) - 2, R_RISCV_JAL)
                    };
                    let v = match self.eval(expr, dot, 0)? {
                        Val::Abs(v) => Some(v),
                        Val::Rel { sym, add } => match local_offset(self, sym, add) {
                            Some(v) => Some(v),
                            None => {
                                self.reloc(section, offset, rtype, Some((sym, add)));
                                None
                            }
                        },
                    };
                    if let Some(v) = v {
                        if !(lo..=hi).contains(&v) || v % 2 != 0 {
                            return Err(Diagnostic::error(
                                &span,
                                format!("branch offset {v} is out of range: allowed {lo}..={hi} in multiples of 2"),
                            ));
                        }
                        imm = v as i32;
                    }
                }
                (ImmUse::CallPlt | ImmUse::Call, None) => {
                    let rtype = if *usage == ImmUse::Call { R_RISCV_CALL } else { R_RISCV_CALL_PLT };
                    match self.eval(expr, dot, 0)? {
                        Val::Rel { sym, add } => self.reloc(section, offset, rtype, Some((sym, add))),
                        Val::Abs(v) => {
                            self.reloc(section, offset, rtype, None);
                            if let Some(r) = self.sections[section].relocs.last_mut() {
                                r.addend = v;
                            }
                        }
                    }
                }
            }
        }
        let word = match mi.word {
            Word::Inst(mut inst) => {
                inst.imm = imm;
                encode(&inst).map_err(|e| Diagnostic::error(&mi.span, e.to_string()))?
            }
            Word::Raw(bits, kind) => place_imm(kind, bits, imm),
        };
        // An object whose code uses Xrt says so in its attributes, however it was written.
        if decode(word).is_some_and(|i| i.op.spec().ext == Extension::Xrt) {
            self.uses_xrt = true;
        }
        Ok(word)
    }
}
