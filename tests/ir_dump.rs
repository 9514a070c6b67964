// Throwaway: dumps the IR of every scenario and stdlib file, for byte comparison.
#[test]
fn dump() {
    let out = std::env::var("IR_OUT").unwrap();
    std::fs::create_dir_all(&out).unwrap();
    let mut files: Vec<_> = std::fs::read_dir("scenarios")
        .unwrap()
        .chain(std::fs::read_dir("stdlib").unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "dvti"))
        .collect();
    files.sort();
    for f in files {
        let p = f.to_string_lossy().to_string();
        let c = dvti::resolve::check_files(&[p.as_str()]);
        let text = format!(
            "{}\n{}",
            serde_json::to_string_pretty(&c.modules).unwrap(),
            dvti::diag::render_plain(&c.diagnostics)
        );
        std::fs::write(
            format!("{out}/{}.json", f.file_name().unwrap().to_string_lossy()),
            text,
        )
        .unwrap();
    }
}
