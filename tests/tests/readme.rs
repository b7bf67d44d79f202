//! README claims only what the code has: its table of training presets is the preset
//! registry (`gesticam_host::recognition::train::presets::PRESETS`), name for name and word for
//! word, in order.

use gesticam_host::recognition::train::presets::PRESETS;

#[test]
fn readme_lists_the_preset_registry() {
    let path = gesticam_tests::workspace_root().join("README.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text
        .find("<!-- presets:")
        .expect("README.md has a <!-- presets: … --> marker");
    let end = text[start..]
        .find("<!-- /presets -->")
        .expect("README.md closes the presets table")
        + start;
    let rows: Vec<(String, String)> = text[start..end]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").collect();
            (
                cells[0].trim().trim_matches('`').to_string(),
                cells[1].trim().to_string(),
            )
        })
        .collect();
    let registry: Vec<(String, String)> = PRESETS
        .iter()
        .map(|p| (p.name.to_string(), p.summary.to_string()))
        .collect();
    assert_eq!(
        rows, registry,
        "README.md's preset table differs from the registry"
    );
}
