//! Root package: holds the closed-loop suites in `tests/`.
