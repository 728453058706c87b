//! Reading the configuration's tagged enums (`[arbitration] rule = ...`, `[merge]`,
//! `[coverage.stopping]`, `[observation.subspace]`) so that a key left out keeps its default,
//! as it does in every other section: the tag itself defaults to the default variant, and each
//! variant's fields default to that variant's documented defaults. A key that belongs to another
//! variant is an error naming the key, the tag's value and the variants it does belong to.
//!
//! Serialising stays serde's derived, internally tagged form, which this reads back unchanged.

/// Which keys each variant takes: `(tag value, keys)`.
pub(crate) type VariantKeys = &'static [(&'static str, &'static [&'static str])];

/// Checks that `tag` names a variant of `variants` and that every key in `present` belongs to
/// it; `section` and `tag_key` name the place for the message.
pub(crate) fn check_keys(
    section: &str,
    tag_key: &str,
    tag: &str,
    variants: VariantKeys,
    present: &[(&'static str, bool)],
) -> Result<(), String> {
    let names = || {
        variants
            .iter()
            .map(|(v, _)| format!("\"{v}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some((_, keys)) = variants.iter().find(|(v, _)| *v == tag) else {
        return Err(format!(
            "[{section}] {tag_key} = \"{tag}\": expected one of {}",
            names()
        ));
    };
    if let Some((key, _)) = present.iter().find(|(k, on)| *on && !keys.contains(k)) {
        let owners: Vec<String> = variants
            .iter()
            .filter(|(_, ks)| ks.contains(key))
            .map(|(v, _)| format!("\"{v}\""))
            .collect();
        return Err(format!(
            "[{section}] {key} is not a key of {tag_key} = \"{tag}\"; it belongs to {tag_key} = {} \
             (set {tag_key} too)",
            owners.join(" or ")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const VARIANTS: VariantKeys = &[("a", &["x"]), ("b", &["x", "y"]), ("c", &[])];

    #[test]
    fn keys_of_the_variant_pass_and_others_are_named() {
        assert!(check_keys("s", "rule", "b", VARIANTS, &[("x", true), ("y", true)]).is_ok());
        assert!(check_keys("s", "rule", "a", VARIANTS, &[("x", true), ("y", false)]).is_ok());
        let e = check_keys("s", "rule", "a", VARIANTS, &[("y", true)]).unwrap_err();
        assert!(e.contains("[s] y is not a key of rule = \"a\""), "{e}");
        assert!(e.contains("rule = \"b\""), "{e}");
        let e = check_keys("s", "rule", "d", VARIANTS, &[]).unwrap_err();
        assert!(e.contains("expected one of \"a\", \"b\", \"c\""), "{e}");
    }
}
