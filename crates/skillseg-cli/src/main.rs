fn main() {
    println!("skillseg: work in progress");
}
