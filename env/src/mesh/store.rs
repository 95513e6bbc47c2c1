//! Keeping what is slow to derive from a mesh between processes: the convex decomposition's
//! hulls (VHACD, about a second for the 5,000-triangle mug) and the rests found by dropping.
//!
//! This crate writes no files, so the keeping is the caller's: a binary installs a
//! [`DerivedStore`] once ([`set_derived_store`]; `afford` puts one beside its battery cache),
//! and every later derivation in the process first asks it. A value is stored as JSON under a
//! key naming everything it was derived from (the mesh's fingerprint, its scale and the
//! decomposition's parameters; for rests the whole object entry), and read back only if the
//! stored key is that key and the value parses: anything else is derived again and stored
//! over. What is read back is the derivation's own output, so a cached world is the same, bit
//! for bit, as one derived afresh.

use std::sync::{Arc, RwLock};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Somewhere to keep derived mesh data by key (a folder of files, say). Both calls are best
/// effort: a store that cannot read or write just makes the world derive again.
pub trait DerivedStore: Send + Sync {
    /// The bytes stored under `key`, if any.
    fn get(&self, key: &str) -> Option<Vec<u8>>;
    /// Stores `bytes` under `key`.
    fn put(&self, key: &str, bytes: &[u8]);
    /// The bytes stored under `key` were not believed (`problem`: not an entry, or a checksum
    /// that does not match: an edited or damaged value), so the value is derived again and
    /// stored over them; a store may tell its user (the default says nothing).
    fn rejected(&self, key: &str, problem: &str) {
        let _ = (key, problem);
    }
}

static STORE: RwLock<Option<Arc<dyn DerivedStore>>> = RwLock::new(None);

/// Installs `store` for the rest of the process (replacing any earlier one).
pub fn set_derived_store(store: Arc<dyn DerivedStore>) {
    let mut slot = STORE
        .write()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    *slot = Some(store);
}

/// What the store records under a key: the key's full text beside the value, so two keys
/// whose hashes meet are told apart, and a checksum of the value's JSON, so an edited or
/// damaged value is not believed.
#[derive(Serialize, serde::Deserialize)]
struct Entry<T> {
    key: String,
    checksum: String,
    value: T,
}

/// The FNV-1a hash of `value`'s JSON, as 16 hex digits (`None` if it does not serialise).
fn checksum<T: Serialize>(value: &T) -> Option<String> {
    let bytes = serde_json::to_vec(value).ok()?;
    Some(format!("{:016x}", afford_seeds::fnv1a(&bytes)))
}

/// The value stored under `key`, or `derive`'s (then stored) when there is none that reads
/// back; without a store, `derive`'s.
pub(crate) fn derived<T, E>(key: &str, derive: impl FnOnce() -> Result<T, E>) -> Result<T, E>
where
    T: Serialize + DeserializeOwned,
{
    let store = STORE
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
        .clone();
    let Some(store) = store else {
        return derive();
    };
    if let Some(bytes) = store.get(key) {
        match serde_json::from_slice::<Entry<T>>(&bytes) {
            // Another key whose name's hash is the same: not this value, and not damaged.
            Ok(entry) if entry.key != key => {}
            Ok(entry) if checksum(&entry.value).as_ref() == Some(&entry.checksum) => {
                return Ok(entry.value);
            }
            Ok(_) => store.rejected(key, "its checksum does not match its contents"),
            Err(e) => store.rejected(key, &format!("not a derived-value entry ({e})")),
        }
    }
    let value = derive()?;
    if let Some(checksum) = checksum(&value) {
        let entry = Entry {
            key: key.to_string(),
            checksum,
            value,
        };
        if let Ok(bytes) = serde_json::to_vec(&entry) {
            store.put(key, &bytes);
        }
        return Ok(entry.value);
    }
    Ok(value)
}
