//! The derived store: decompositions and dropped rests are kept under their keys, read back
//! (a planted value with a valid checksum is believed), and derived again when a stored value
//! is damaged. Its own test binary, because the store is process-wide.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use afford_env::{Catalogue, DerivedStore, mug_obj, set_derived_store};

#[derive(Default)]
struct Recording {
    values: Mutex<BTreeMap<String, Vec<u8>>>,
    puts: Mutex<Vec<String>>,
}

impl DerivedStore for Recording {
    fn get(&self, key: &str) -> Option<Vec<u8>> {
        self.values.lock().unwrap().get(key).cloned()
    }

    fn put(&self, key: &str, bytes: &[u8]) {
        self.values
            .lock()
            .unwrap()
            .insert(key.to_string(), bytes.to_vec());
        self.puts.lock().unwrap().push(key.to_string());
    }
}

const MUG: &str = r#"
[[object]]
name = "cup"
set = "test"
material = "ceramic"
density = 2400.0
friction = 0.55
restitution = 0.1

[[object.part]]
geometry = { kind = "mesh", file = "mug.obj" }
colour = [40, 110, 200]
"#;

#[test]
fn decompositions_and_rests_are_kept_read_back_and_rederived_when_damaged() {
    let store = Arc::new(Recording::default());
    set_derived_store(store.clone());
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mug.obj"), mug_obj(16, Some(0.004))).unwrap();
    let file = dir.path().join("cup.toml");
    std::fs::write(&file, MUG).unwrap();
    let load = || {
        let catalogue = Catalogue::resolve(Some(&file)).unwrap();
        catalogue.find("cup").unwrap().clone()
    };

    let first = load();
    let puts = store.puts.lock().unwrap().clone();
    let kinds: Vec<&str> = puts
        .iter()
        .map(|k| k.split('\u{1f}').next().unwrap())
        .collect();
    assert_eq!(kinds, ["hulls", "rests"], "{puts:?}");
    let rests_key = puts[1].clone();
    let hulls: serde_json::Value = serde_json::from_slice(&store.get(&puts[0]).unwrap()).unwrap();
    assert!(
        hulls["value"].as_array().unwrap().len() > 1,
        "a non-convex mug"
    );

    // Read back: the same rests, nothing derived or stored again.
    assert_eq!(load(), first);
    assert_eq!(store.puts.lock().unwrap().len(), 2);

    // A planted value with a valid checksum is what the world uses.
    let mut entry: serde_json::Value =
        serde_json::from_slice(&store.get(&rests_key).unwrap()).unwrap();
    entry["value"] =
        serde_json::json!([{"name": "planted", "rotation": [0.0, 0.0, 0.0], "weight": 1.0}]);
    let value = serde_json::to_vec(&entry["value"]).unwrap();
    entry["checksum"] = format!("{:016x}", afford_seeds::fnv1a(&value)).into();
    store
        .values
        .lock()
        .unwrap()
        .insert(rests_key.clone(), serde_json::to_vec(&entry).unwrap());
    assert_eq!(load().rests[0].name, "planted");

    // A damaged value (checksum no longer matching) is derived again and stored over.
    entry["value"][0]["weight"] = 2.0.into();
    store
        .values
        .lock()
        .unwrap()
        .insert(rests_key.clone(), serde_json::to_vec(&entry).unwrap());
    assert_eq!(load(), first);
    assert_eq!(store.puts.lock().unwrap().len(), 3);
}
