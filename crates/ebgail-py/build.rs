//! PyO3 links test binaries against libpython (maturin's wheel builds set
//! `PYO3_BUILD_EXTENSION_MODULE` and do not); the rpath lets `cargo test` find a libpython that
//! is not on the loader's path, as with pyenv's or a virtual environment's interpreter.

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
}
