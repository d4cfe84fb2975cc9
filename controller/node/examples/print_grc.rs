//! Prints the GRC default configuration file.
fn main() {
    print!(
        "{}",
        controller_node::ConfigFile::from_config(&controller::Config::GRC).to_toml_string()
    );
}
