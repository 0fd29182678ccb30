//! Tests of `absbench run | compare | paper`.
