//! tst-sim
