//! Unit tests of the sweep core.
