//! SIL test support (see `tests/tests/`).
