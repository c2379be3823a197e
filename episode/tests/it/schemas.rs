//! The copies of the record's JSON Schemas in `episode/schemas/` are the generated ones.
//!
//! After a change to a record type, `EPISODE_WRITE_SCHEMAS=1 cargo test --workspace --
//! schemas` writes them again (and this test then passes).

use std::path::Path;

#[test]
fn the_checked_in_schemas_are_the_generated_ones() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas");
    let write = std::env::var_os("EPISODE_WRITE_SCHEMAS").is_some();
    let documents = episode::recording::schemas();
    let mut stale = Vec::new();
    for d in &documents {
        let path = dir.join(&d.file_name);
        let generated = episode::schema::text(&d.schema);
        if write {
            std::fs::write(&path, &generated).unwrap();
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(generated.as_str()) {
            stale.push(d.file_name.clone());
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from the generated schemas: run \
         `EPISODE_WRITE_SCHEMAS=1 cargo test --workspace -- schemas`"
    );
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut names: Vec<String> = documents.into_iter().map(|d| d.file_name).collect();
    names.sort();
    assert_eq!(files, names, "one file per schema, none other");
}
