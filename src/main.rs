//! The `vkdefer` binary: the command line is in [`cli`], the windowed demo in [`app`].

mod app;
mod cli;

fn main() {
    cli::main();
}
