//! Bad bridge files give clear errors that name the key and what was expected.

use railbridge_bridge::fe::{BridgeModel, FeError};

const GOOD: &str = r#"
[deck]
spans_m = [30.0, 30.0]
section = "deck"
[sections.deck]
youngs_modulus_pa = 3.6e10
shear_modulus_pa = 1.5e10
area_m2 = 8.0
iy_m4 = 6.0
iz_m4 = 20.0
torsion_constant_m4 = 10.0
mass_kg_per_m = 2.0e4
polar_mass_moment_kg_m2_per_m = 2.5e5
[[supports]]
at_m = [0.0, 60.0]
fixed = ["uy", "uz", "rx"]
[[supports]]
at_m = [30.0]
fixed = ["uy", "uz"]
[[supports]]
at_m = [0.0]
fixed = ["ux"]
"#;

fn err(text: &str) -> String {
    let e = BridgeModel::from_toml_str(text).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    msg
}

#[test]
fn the_good_file_builds() {
    let m = BridgeModel::from_toml_str(GOOD).unwrap();
    assert_eq!(m.n_deck_elements, 60);
}

#[test]
fn too_many_elements_is_an_error_not_an_allocation() {
    let msg = err(&GOOD.replace("spans_m = [30.0, 30.0]", "spans_m = [30.0e12, 30.0e12]"));
    assert!(
        msg.contains("deck.element_length_m") && msg.contains("at most 100000 elements"),
        "{msg}"
    );
    let msg = err(&GOOD.replace(
        "section = \"deck\"",
        "section = \"deck\"\nelement_length_m = 1e-300",
    ));
    assert!(msg.contains("deck.element_length_m"), "{msg}");
    let piers = "[[piers]]\nat_m = [30.0]\nheight_m = 1e9\nsection = \"deck\"\n";
    let msg = err(&format!("{GOOD}{piers}"));
    assert!(
        msg.contains("piers[0].element_length_m") && msg.contains("at most"),
        "{msg}"
    );
}

#[test]
fn negative_span_length_names_the_span() {
    let msg = err(&GOOD.replace("spans_m = [30.0, 30.0]", "spans_m = [30.0, -30.0]"));
    assert!(
        msg.contains("deck.spans_m[1]") && msg.contains("positive"),
        "{msg}"
    );
}

#[test]
fn too_few_supports_is_a_mechanism() {
    // No lateral restraint anywhere and no longitudinal one.
    let text = GOOD
        .replace(
            "fixed = [\"uy\", \"uz\", \"rx\"]",
            "fixed = [\"uz\", \"rx\"]",
        )
        .replace("fixed = [\"uy\", \"uz\"]", "fixed = [\"uz\"]")
        .replace("fixed = [\"ux\"]", "fixed = [\"uz\"]");
    let e = BridgeModel::from_toml_str(&text).unwrap_err();
    assert!(matches!(e, FeError::Mechanism { .. }));
    let msg = e.to_string();
    println!("{msg}");
    assert!(
        msg.contains("mechanism") && msg.contains("lateral") && msg.contains("longitudinal"),
        "{msg}"
    );
    // Torsion restrained nowhere.
    let msg = err(&GOOD.replace(
        "fixed = [\"uy\", \"uz\", \"rx\"]",
        "fixed = [\"uy\", \"uz\"]",
    ));
    assert!(msg.contains("torsion"), "{msg}");
}

#[test]
fn unknown_key_is_named() {
    let msg = err(&GOOD.replace("area_m2 = 8.0", "area_m2 = 8.0\narea = 8.0"));
    assert!(
        msg.contains("sections.deck") && msg.contains("area"),
        "{msg}"
    );
    let msg = err(&GOOD.replace("fixed = [\"ux\"]", "fixed = [\"ux\"]\nfree = [\"uy\"]"));
    assert!(msg.contains("supports[2]") && msg.contains("free"), "{msg}");
}

#[test]
fn missing_section_data_is_named() {
    let msg = err(&GOOD.replace("iy_m4 = 6.0\n", ""));
    assert!(
        msg.contains("sections.deck") && msg.contains("iy_m4"),
        "{msg}"
    );
    let msg = err(&GOOD.replace("section = \"deck\"", "section = \"box\""));
    assert!(msg.contains("deck.section") && msg.contains("box"), "{msg}");
    let msg = err(&GOOD.replace("section = \"deck\"\n", ""));
    assert!(msg.contains("deck.section"), "{msg}");
}

#[test]
fn bad_values_are_named() {
    let msg = err(&GOOD.replace("iz_m4 = 20.0", "iz_m4 = 0.0"));
    assert!(msg.contains("sections.deck.iz_m4"), "{msg}");
    let msg = err(&GOOD.replace("at_m = [30.0]", "at_m = [30.5]\n"));
    assert!(
        msg.contains("supports[1].at_m[0]") && msg.contains("not a deck node"),
        "{msg}"
    );
    let msg = err(&GOOD.replace("fixed = [\"ux\"]", "fixed = [\"uq\"]"));
    assert!(
        msg.contains("supports[2].fixed") && msg.contains("ux"),
        "{msg}"
    );
    let msg = err(&format!(
        "{GOOD}\n[damping]\nkind = \"modal\"\nratio = 2.0\n"
    ));
    assert!(msg.contains("damping.ratio"), "{msg}");
    let msg = err("[deck\nspans_m = [1.0]");
    assert!(msg.contains("TOML"), "{msg}");
}
