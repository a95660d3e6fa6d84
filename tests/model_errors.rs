use dtilde::symbolic::Model;
#[test]
fn scratch() {
    let order255 = format!(
        "frame A; vector p moves in A; derive e = d[A]({}_p);",
        "dA".repeat(255)
    );
    let order9 = format!(
        "frame A; vector p moves in A; derive e = {}_p;",
        "dA".repeat(9)
    );
    let cases: Vec<String> = [
        "frame A; vector p fixed in B;",
        "frame A; frame B in C turns w;",
        "frame A; vector p moves in A; derive e = d[C](p);",
        "frame A;\nframe A;",
        "frame A;\nframe B;",
        "frame A; frame B in C turns u; frame C in B turns v;",
        "frame B in C turns u; frame C in B turns v;",
        "frame B in B turns u; frame A;",
        "scalar m;",
        "",
        "frame A; vector p fixed in A; scalar p;",
        "frame A; vector p fixed in B; frame B in A turns p;",
        "frame A; vector p moves in A; let p = p;",
        "frame A; mode m {} mode m {}",
        "frame A; vector p moves in A; derive e = p; derive e = p;",
        "frame A; derive e = q;",
        "frame A; frame B in A turns w; vector p fixed in B; derive e = dB_p;",
        "frame A; frame B in A turns w; vector p fixed in B; mode m { zero dB_p; }",
        "frame A; mode m { zero q; }",
        "frame A; mode m { small q degree 2; }",
        "frame A; scalar k; mode m { fixed k; }",
        "frame A; vector p moves in A; let c = p; mode m { fixed c; }",
        "frame A; vector p moves in A; scalar k; derive e = p + k;",
        "frame A; vector p moves in A; derive e = p * p;",
        "frame A; vector p moves in A; scalar k; derive e = p ^ k;",
        "frame A; vector p moves in A; scalar k; derive e = dot(p, k);",
        "frame A; vector p moves in A; derive e = dot(p, p);",
        "frame A; vector p moves in A; derive e = p / 0;",
        "frame A; vector p moves in A; derive e = d[A; 9](p);",
        "frame A; vector p moves in A; derive e = d[A; 5](d[A; 4](p));",
        "frame A; vector p moves in A; let x = d[A; 5](p); derive e = d[A; 4](x);",
        "frame A; vector p moves in A; scalar k; derive e = d[A](k) * p;",
        "frame A; mode general { }",
        "frame A; vector p moves in A; derive e = 2;",
        "frame A; vector p moves in A; derive e = -k;",
        "frame A; vector p moves in A; derive e = p - 1;",
        &order255,
        &order9,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for c in &cases {
        match Model::parse(c) {
            Ok(m) => {
                let r: Vec<String> = m
                    .equations
                    .iter()
                    .map(|e| match m.derive(&e.name, "general") {
                        Ok(d) => format!("ok {} terms {:?}", d.form().len(), m.inputs(d.form())),
                        Err(e) => format!("derive err {e}"),
                    })
                    .collect();
                println!("{c:?}\n   => OK {r:?}");
            }
            Err(e) => println!("{c:?}\n   => {:?} {e}", e.line_column()),
        }
    }
}
