//! Any text as a handles file: an error or handles that round-trip, never a panic.
#![no_main]

use arap::io::handles::{handles_to_json, parse_handles};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(handles) = parse_handles(text) {
        assert_eq!(parse_handles(&handles_to_json(&handles)).expect("written handles read back"), handles);
    }
});
