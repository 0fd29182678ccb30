//! The bench console: one web page, served by the binary, and the JSON / WebSocket API under
//! `/api/` that the page itself uses (see `docs/console.md`).
