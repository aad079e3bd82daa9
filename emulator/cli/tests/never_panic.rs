//! Board configurations and DRAM traces of any content give a result or a located error,
//! never a panic or a hang: random text, and valid files with lines damaged. CI fixes the
//! seed (`PROPTEST_RNG_SEED` in `.ci/run`); `MACHRT_FUZZ_CASES=N` runs N cases each for a
//! long search (README, "How it is checked").

use machrt::config::BoardConfig;
use machrt::timing::dram::trace;
use proptest::prelude::*;

/// A complete board file (every field, as `machrt config` prints it).
fn board_text() -> String {
    machrt::config::annotated_toml(&BoardConfig::default())
}

/// A value a damaged line may take.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        "[ -~]{0,12}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(machrt_isa::fuzz_cases(200)))]

    #[test]
    fn board_files_with_damaged_lines(edits in prop::collection::vec((any::<prop::sample::Index>(), value()), 1..6)) {
        let mut lines: Vec<String> = board_text().lines().map(String::from).collect();
        for (at, v) in edits {
            let i = at.index(lines.len());
            // Keep the key, replace the value (or the whole line if it has none).
            lines[i] = match lines[i].split_once('=') {
                Some((k, _)) => format!("{k}= {v}"),
                None => v,
            };
        }
        let text = lines.join("\n");
        if let Ok(c) = BoardConfig::parse("fuzz.toml", &text) {
            let _ = c.validate();
        }
    }

    #[test]
    fn board_files_of_random_text(text in "[ -~\n\\[\\]=\"]{0,200}") {
        let _ = BoardConfig::parse("fuzz.toml", &text);
    }

    #[test]
    fn dram_traces_of_random_lines(lines in prop::collection::vec(prop_oneof![
        (any::<u32>(), any::<bool>(), 0u64..1_000_000).prop_map(|(a, w, c)| format!("{a:#x} {} {c}", if w { "WRITE" } else { "READ" })),
        (any::<u64>(), any::<u64>()).prop_map(|(a, c)| format!("{a:#x} READ {c}")),
        "[ -~]{0,24}",
    ], 0..40)) {
        let text = lines.join("\n");
        if let Ok(requests) = trace::parse(&text) {
            let r = trace::replay(&machrt::timing::config::DramConfig::default(), 64, &requests);
            prop_assert_eq!(r.reads + r.writes, requests.len() as u64);
        }
    }
}
