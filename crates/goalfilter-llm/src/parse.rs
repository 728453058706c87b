//! Reading a model's answer: JSON as the schema asks (`{"action", "object", "target"}`), or
//! `{"goal": "ACTION(OBJECT)"}`, or prose with a goal somewhere in it. Tolerant, and it never
//! panics: whatever the model wrote becomes one raw proposal for the core to parse and bin, or
//! nothing when no goal can be found.

use serde_json::Value;

use crate::canon::VERB_SYNONYMS;

/// The goal text in one answer, if there is one.
pub fn goal_text(answer: &str) -> Option<String> {
    let trimmed = strip_fences(answer.trim());
    if let Ok(value) = serde_json::from_str::<Value>(trimmed)
        && let Some(text) = from_json(&value)
    {
        return Some(text);
    }
    // A JSON object somewhere inside prose.
    if let (Some(start), Some(end)) = (trimmed.find('{'), trimmed.rfind('}'))
        && start < end
        && let Ok(value) = serde_json::from_str::<Value>(&trimmed[start..=end])
        && let Some(text) = from_json(&value)
    {
        return Some(text);
    }
    call_in_prose(trimmed)
}

fn strip_fences(text: &str) -> &str {
    let text = text
        .strip_prefix("```json")
        .or_else(|| text.strip_prefix("```"))
        .unwrap_or(text);
    text.strip_suffix("```").unwrap_or(text).trim()
}

fn from_json(value: &Value) -> Option<String> {
    let value = match value {
        Value::Array(items) => items.first()?,
        other => other,
    };
    if let Some(goal) = value.get("goal").and_then(Value::as_str) {
        return Some(goal.trim().to_owned());
    }
    let action = value.get("action")?.as_str()?.trim();
    let object = value.get("object")?.as_str()?.trim();
    match value.get("target").and_then(Value::as_str).map(str::trim) {
        Some(target) if !target.is_empty() => Some(format!("{action}({object}, {target})")),
        _ => Some(format!("{action}({object})")),
    }
}

/// The first `word(args)` in prose. The verb is the word before the parenthesis, or the last two
/// words when together they are a known wording (`pick up(sponge)` → `pick_up(sponge)`).
fn call_in_prose(text: &str) -> Option<String> {
    let open = text.find('(')?;
    let close = open + text[open..].find(')')?;
    let before = &text[..open];
    let verb_start = before
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ' '))
        .map_or(0, |i| {
            i + before[i..].chars().next().map_or(1, char::len_utf8)
        });
    let verb = before[verb_start..].trim();
    let words: Vec<&str> = verb.split_whitespace().collect();
    let last_two = words[words.len().saturating_sub(2)..].join("_");
    let lower = last_two.to_lowercase();
    let known = VERB_SYNONYMS
        .iter()
        .any(|(_, wordings)| wordings.contains(&lower.as_str()));
    let verb = if known {
        last_two
    } else {
        words.last().map_or_else(String::new, |w| (*w).to_owned())
    };
    if verb.is_empty() {
        return None;
    }
    Some(format!("{verb}({})", &text[open + 1..close]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_in_every_shape_give_the_goal() {
        let cases = [
            (
                r#"{"action": "open", "object": "oven", "target": null}"#,
                Some("open(oven)"),
            ),
            (
                r#"{"action":"place","object":"bread","target":"oven"}"#,
                Some("place(bread, oven)"),
            ),
            (
                r#"```json
{"goal": "pick(sponge)"}
```"#,
                Some("pick(sponge)"),
            ),
            (
                r#"Sure! Here you go: {"goal": "wipe(plate)"} Hope it helps."#,
                Some("wipe(plate)"),
            ),
            (
                "I think the person wants to pick up(sponge) now.",
                Some("pick_up(sponge)"),
            ),
            ("I would say open(oven) is next.", Some("open(oven)")),
            ("Open(Oven)", Some("Open(Oven)")),
            ("The person is probably hungry.", None),
            (r#"{"action": "open", "obj"#, None),
            ("", None),
        ];
        for (answer, want) in cases {
            assert_eq!(goal_text(answer).as_deref(), want, "{answer:?}");
        }
    }
}
