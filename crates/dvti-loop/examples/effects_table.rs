fn main() {
    print!("{}", dvti_loop::effects::registry::markdown_table());
}
