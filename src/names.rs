//! Names of the library's option enums (formats, loop modes, methods) as they appear in files,
//! reports and on the command line, without a command-line dependency in the library.
//!
//! Each such enum derives serde with a `rename_all` rule and lists its names in a `NAMES`
//! constant; [`from_name`] parses a name through serde, so the names in reports and the names
//! accepted on the command line are one and the same.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Parse one of an enum's names (`"json"`, `"sparse-lu"`, ...). `None` if it is not one.
pub fn from_name<T: DeserializeOwned>(s: &str) -> Option<T> {
    serde_json::from_value(serde_json::Value::String(s.to_string())).ok()
}

/// The name of a value, as serde writes it.
pub fn name_of<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loops::{LoopsMode, McbMethod};
    use crate::scene::Format;
    use crate::solve::Method;

    /// Every listed name parses to a value that writes back as the same name.
    #[test]
    fn names_round_trip_through_serde() {
        fn check<T: DeserializeOwned + Serialize>(names: &[&str]) {
            for n in names {
                let v: T = from_name(n).unwrap_or_else(|| panic!("{n} does not parse"));
                assert_eq!(name_of(&v), *n);
            }
            assert!(from_name::<T>("no-such-name").is_none());
        }
        check::<Format>(Format::NAMES);
        check::<LoopsMode>(LoopsMode::NAMES);
        check::<McbMethod>(McbMethod::NAMES);
        check::<Method>(Method::NAMES);
        check::<crate::contact::ContactRule>(crate::contact::ContactRule::NAMES);
        check::<crate::dem::jam::Relax>(crate::dem::jam::Relax::NAMES);
        check::<crate::ensemble::Stress>(crate::ensemble::Stress::NAMES);
        check::<crate::dem::jam_sweep::Start>(crate::dem::jam_sweep::Start::NAMES);
    }
}
