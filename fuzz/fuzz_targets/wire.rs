//! Feeds arbitrary bytes to the wire protocol's decoder (`absbench_link::wire::decode`): never a
//! panic, and whatever decodes encodes back to the very same bytes.
#![no_main]

use absbench_link::wire::{self, MAX_DATAGRAM};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok((header, message)) = wire::decode(data) else {
        return;
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = wire::encode(&header, &message, &mut buf).expect("a decoded message fits");
    assert_eq!(&buf[..n], data, "decode → encode changed the datagram");
});
