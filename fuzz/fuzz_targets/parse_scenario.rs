//! libFuzzer target: arbitrary bytes as a scenario file, through the code path of `vrpg run`
//! (parse + validate, build, a few closed-loop steps). Properties (a violation aborts the fuzzer):
//! no panic; every error is one line; a scenario that validates builds and runs without a
//! non-finite signal in its first steps.
#![no_main]

use libfuzzer_sys::fuzz_target;
use vrp_guidance::sim::NullRecorder;

fuzz_target!(|data: &[u8]| {
    // The CLI reads files with read_to_string: non-UTF-8 is an I/O error before parsing.
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match vrpg::config::parse_scenario(text, "fuzz.toml") {
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "multi-line error: {msg:?}");
        }
        Ok(scn) => {
            let mut sim = scn.build().expect("a validated scenario builds");
            for _ in 0..50 {
                sim.step(&mut NullRecorder)
                    .expect("a validated scenario runs its first steps");
            }
        }
    }
});
