fn main() {
    std::process::exit(percolate::cli::main());
}
