//! The host a figure was measured on: its CPU as the operating system names it, so that every
//! speed figure (`machrt bench`, a render's report) carries the machine it came from. VMs of
//! one name differ by generation, so the family, model and clock go with the name.

/// The host CPU: on Linux its name, family, model and clock from `/proc/cpuinfo`; elsewhere,
/// or when that cannot be read, the architecture alone.
pub fn name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| describe(&text))
        .unwrap_or_else(|| format!("unknown {} CPU", std::env::consts::ARCH))
}

/// The first processor's description in a `/proc/cpuinfo` text: `None` without a model name.
fn describe(cpuinfo: &str) -> Option<String> {
    // Fields of the first processor only: the text repeats them per logical CPU.
    let first = cpuinfo.split("\n\n").next().unwrap_or("");
    let field = |key: &str| {
        first.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == key).then(|| v.trim().to_string()).filter(|v| !v.is_empty())
        })
    };
    let name = field("model name")?;
    let mut detail = Vec::new();
    if let Some(f) = field("cpu family") {
        detail.push(format!("family {f}"));
    }
    if let Some(m) = field("model") {
        detail.push(format!("model {m}"));
    }
    if let Some(mhz) = field("cpu MHz").and_then(|m| m.parse::<f64>().ok()) {
        detail.push(format!("{mhz:.0} MHz"));
    }
    Some(if detail.is_empty() { name } else { format!("{name} ({})", detail.join(", ")) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_first_processor_with_its_family_model_and_clock() {
        let text = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 1\n\
                    model name\t: AMD EPYC\ncpu MHz\t\t: 1996.249\n\nprocessor\t: 1\ncpu family\t: 25\n\
                    model\t\t: 9\nmodel name\t: Other\n";
        assert_eq!(describe(text).as_deref(), Some("AMD EPYC (family 23, model 1, 1996 MHz)"));
    }

    #[test]
    fn a_processor_without_the_details_is_named_alone() {
        assert_eq!(describe("model name : Some CPU\n").as_deref(), Some("Some CPU"));
        // An Arm host's text has no model name: the caller falls back to the architecture.
        assert_eq!(describe("processor : 0\nBogoMIPS : 50.00\nCPU part : 0xd0c\n"), None);
        assert_eq!(describe(""), None);
        assert_eq!(describe("model name :\ncpu MHz : fast\n"), None);
    }

    #[test]
    fn this_host_has_a_description() {
        assert!(!name().is_empty());
    }
}
