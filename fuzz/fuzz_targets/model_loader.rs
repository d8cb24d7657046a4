//! The model loader on arbitrary bytes: parsing and checking a model file never panics, and
//! a file that passes the checks recognises a short recording without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillseg_recognize::{ModelFile, ModelHeader};
use std::sync::Arc;

fuzz_target!(|data: &[u8]| {
    // The CLI's order (crates/skillseg-cli/src/data.rs): header first, then the whole file.
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(data) else {
        return;
    };
    let Ok(header) = serde_json::from_value::<ModelHeader>(value.clone()) else {
        return;
    };
    if header.check().is_err() {
        return;
    }
    let Ok(file) = serde_json::from_value::<ModelFile>(value) else {
        return;
    };
    if file.check().is_err() {
        return;
    }
    let samples = skillseg_fuzz::decode_samples(&skillseg_fuzz::script());
    skillseg_fuzz::recognise_online(Arc::new(file.model), &samples);
});
