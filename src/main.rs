fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut map = reach::span::SourceMap::default();
    let id = map.add(path.clone(), text.clone());
    let parsed = reach::syntax::parse(id, &text);
    println!("{} items", parsed.module.items.len());
    print!("{}", reach::diag::render_human(&map, &parsed.diagnostics, reach::diag::ColorMode::Never));
}
