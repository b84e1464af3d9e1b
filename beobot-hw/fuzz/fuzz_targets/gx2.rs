#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = beobot_hw::gx2::parse_reply(data);
    let _ = beobot_hw::gx2::parse_aspp_reply(data);
    beobot_hw_fuzz::check(beobot_hw::gx2::Gx2Framer, data);
    beobot_hw_fuzz::check(beobot_hw::gx2::AsppFramer, data);
});
