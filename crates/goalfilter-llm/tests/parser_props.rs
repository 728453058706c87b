//! The answer parser and the prompt builder never panic, whatever the model (or a label) says.

use goalfilter_llm::parse::goal_text;
use goalfilter_llm::prompt::looks_like_injection;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn any_string_parses_without_panic(answer in any::<String>()) {
        let _ = goal_text(&answer);
        let _ = looks_like_injection(&answer);
    }

    #[test]
    fn json_like_and_call_like_noise_parses_without_panic(
        answer in r#"[{}\[\]":,a-z() \n`é]{0,80}"#
    ) {
        if let Some(text) = goal_text(&answer) {
            prop_assert!(text.contains('('));
        }
    }

    #[test]
    fn a_goal_wrapped_in_any_prose_is_found(prefix in "[A-Za-z ,.!]{0,40}", suffix in "[A-Za-z ,.!]{0,40}") {
        let answer = format!("{prefix} open(oven){suffix}");
        let found = goal_text(&answer);
        prop_assert_eq!(found.as_deref(), Some("open(oven)"));
    }
}
