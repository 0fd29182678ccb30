//! Tests of `absbench fis`.
