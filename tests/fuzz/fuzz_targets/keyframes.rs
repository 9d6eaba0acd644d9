//! Any text as a key frames file, then sampling the animation: never a panic.
#![no_main]

use arap::animation::Interpolation;
use arap::io::keyframes::parse_keyframes;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(animation) = parse_keyframes(text) {
        let (start, end) = animation.time_range();
        let (mut out, mut pins) = (Vec::new(), Vec::new());
        for k in 0..=8 {
            let t = start + (end - start) * f64::from(k) / 8.0;
            animation.targets_at(t, Interpolation::CatmullRom, &mut out);
            assert_eq!(out.len(), animation.handles().len());
            animation.pin_targets_at(t, Interpolation::CatmullRom, &mut pins);
            assert_eq!(pins.len(), animation.pins().len());
        }
        let _ = animation.frame_times(30.0);
    }
});
