//! scomberctl, the operator tool: command line, mission files, the views of bus messages and
//! what each command does. The binary (`src/bin/scomberctl.rs`) is a thin shell around [`run`](fn@run).

pub mod cli;
pub mod plot;
pub mod record;
pub mod run;
pub mod schema;
pub mod screen;
pub mod view;

pub use cli::{Cli, CtlCommand, ModeArg};
pub use run::{EXIT_BAD_INPUT, EXIT_BUS_FAILURE, EXIT_NO_DAEMON, EXIT_OK, EXIT_REJECTED, Io, run};
