//! The record's JSON Schemas, generated from its types: a type's doc comments are its
//! schema's descriptions, so the schema a file carries says what its writer's code says.
//!
//! Each schema is JSON Schema 2020-12 with its parts inlined (no `$defs`), titled with the
//! name MCAP tools show. [`crate::recording::schemas`] lists every one: the JSON-lines
//! record's line and each JSON channel of an MCAP record; `episode/schemas/` holds copies of
//! them for readers, which a test keeps equal to these.

use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, Schema};
use serde_json::Value;

/// The schema of `T`, titled `title`; a doc comment's lines are joined into one line.
pub fn of<T: JsonSchema>(title: &str) -> Schema {
    let mut schema = SchemaSettings::draft2020_12()
        .with(|s| s.inline_subschemas = true)
        .into_generator()
        .into_root_schema_for::<T>();
    schema.insert("title".to_owned(), title.into());
    if let Some(object) = schema.as_object_mut() {
        join_description_lines(object);
    }
    schema
}

/// `schema` described as `description` (a message's own description, not its type's).
pub fn described(mut schema: Schema, description: &str) -> Schema {
    schema.insert("description".to_owned(), description.into());
    schema
}

fn join_description_lines(object: &mut serde_json::Map<String, Value>) {
    for (key, value) in object.iter_mut() {
        match value {
            Value::String(text) if key == "description" => *text = text.replace('\n', " "),
            Value::Object(inner) => join_description_lines(inner),
            Value::Array(items) => {
                for inner in items.iter_mut().filter_map(Value::as_object_mut) {
                    join_description_lines(inner);
                }
            }
            _ => {}
        }
    }
}

/// `schema` without the properties `names`, required or not.
pub fn without_properties(mut schema: Schema, names: &[&str]) -> Schema {
    if let Some(properties) = schema.get_mut("properties").and_then(|p| p.as_object_mut()) {
        properties.retain(|name, _| !names.contains(&name.as_str()));
    }
    if let Some(required) = schema.get_mut("required").and_then(|r| r.as_array_mut()) {
        required.retain(|name| !name.as_str().is_some_and(|n| names.contains(&n)));
    }
    schema
}

/// `schema` with the properties (and required ones) of `more` added, for a message that
/// is one type's object with another's fields beside.
pub fn with_properties_of(mut schema: Schema, more: &Schema) -> Schema {
    for key in ["properties", "required"] {
        let Some(added) = more.get(key) else {
            continue;
        };
        match (schema.get_mut(key), added) {
            (Some(Value::Object(ours)), Value::Object(theirs)) => {
                ours.extend(theirs.clone());
            }
            (Some(Value::Array(ours)), Value::Array(theirs)) => {
                ours.extend(theirs.iter().cloned());
            }
            _ => {
                schema.insert(key.to_owned(), added.clone());
            }
        }
    }
    schema
}

/// The text of `schema` as its copy holds it: pretty JSON and a final newline.
pub fn text(schema: &Schema) -> String {
    let mut text =
        serde_json::to_string_pretty(schema).unwrap_or_else(|_| unreachable!("a schema is JSON"));
    text.push('\n');
    text
}
