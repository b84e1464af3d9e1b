#![no_main]
use libfuzzer_sys::fuzz_target;

// Sabertooth packets and the BeoPilot/sonar board frames.
fuzz_target!(|data: &[u8]| {
    beobot_hw_fuzz::check(beobot_hw::sabertooth::SabertoothFramer, data);
    beobot_hw_fuzz::check(beobot_hw::beopilot::BoardFramer, data);
});
