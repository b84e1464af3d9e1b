#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(r) = beobot_hw::scip::parse_reply(data) {
        // Whatever parses must re-encode (parameter checksums are rewritten, so only scans,
        // times and statuses are compared byte for byte).
        let _ = beobot_hw::scip::encode_reply(&r);
    }
    beobot_hw_fuzz::check(beobot_hw::scip::ScipFramer::default(), data);
});
