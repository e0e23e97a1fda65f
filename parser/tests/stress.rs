//! Hostile inputs return errors or warnings, never panic or hang.

mod common;

use common::run;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

#[test]
fn deep_brackets_and_blocks() {
    assert!(run(&"[".repeat(100_000)).0.is_err());
    assert!(
        run(&format!("Shape \"s\" \"float x\" {}", "[".repeat(100_000)))
            .0
            .is_err()
    );
    assert!(run(&"]".repeat(100_000)).0.is_err());
    let (res, cat, w) = run(&format!(
        "WorldBegin {}",
        "AttributeBegin\n".repeat(100_000)
    ));
    assert_eq!(res, Ok(()));
    assert_eq!(w.len(), 100_000);
    // Indentation is capped: the normalized text grows linearly with the depth
    assert!(cat.len() < 100 * 100_000, "{} bytes", cat.len());
    let (res, _, w) = run(&"AttributeEnd ".repeat(10_000));
    assert_eq!((res, w.len()), (Ok(()), 10_000));
}

#[test]
fn many_params_are_not_quadratic() {
    let text = format!(
        "WorldBegin Shape \"s\" {}",
        "\"float r\" 1 ".repeat(200_000)
    );
    let (res, _, _) = run(&text);
    assert_eq!(res, Ok(()));
}

#[test]
fn random_bytes() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..2000 {
        let len = (rng.next() % 200) as usize;
        let bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        let _ = run(&String::from_utf8_lossy(&bytes));
    }
}

#[test]
fn random_token_soup() {
    const WORDS: &[&str] = &[
        "WorldBegin",
        "WorldEnd",
        "AttributeBegin",
        "AttributeEnd",
        "TransformBegin",
        "TransformEnd",
        "Shape",
        "Camera",
        "Texture",
        "ObjectBegin",
        "ObjectEnd",
        "MediumInterface",
        "Transform",
        "ActiveTransform",
        "All",
        "LookAt",
        "Include",
        "\"float x\"",
        "\"rgb Kd\"",
        "\"spectrum s\"",
        "\"bool b\"",
        "\"texture t\"",
        "\"integer i\"",
        "\"string s\"",
        "\"blackbody b\"",
        "\"\"",
        "\"a b c\"",
        "[",
        "]",
        "1",
        "-.5",
        "1e40",
        "\"true\"",
        "true",
        "#c\n",
        "\"\\n\"",
        "\"x",
        "\"..\\\\x\"",
        "2.E4",
        "nan",
    ];
    let mut rng = Rng(42);
    for _ in 0..5000 {
        let n = (rng.next() % 40) as usize;
        let text: Vec<&str> = (0..n)
            .map(|_| WORDS[(rng.next() % WORDS.len() as u64) as usize])
            .collect();
        let _ = run(&text.join(" "));
    }
}
