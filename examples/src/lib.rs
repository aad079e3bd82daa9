//! Runnable examples of the machrt libraries; see `src/bin/`.
