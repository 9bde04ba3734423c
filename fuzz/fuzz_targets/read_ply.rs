//! The Ply reader on arbitrary bytes: it returns a mesh or cloud that satisfies the library's
//! invariants, or an error whose message names the file; it never panics, hangs or runs out
//! of memory (the run's `-rss_limit_mb` and `-timeout` catch the last two).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    curvest_fuzz::check_read(data, curvest::io::Format::Ply);
});
