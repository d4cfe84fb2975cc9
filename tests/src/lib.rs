//! Shared helpers for the end-to-end and HIL tests in `tests/tests/`.
