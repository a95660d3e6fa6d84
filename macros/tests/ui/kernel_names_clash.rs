// Two kernels of one Rust name (`a_b_c`: `a` in mode `b_c`, `a_b` in mode `c`): one error, at the
// second equation's name, naming both.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns W;
    vector p fixed in B;
    mode b_c { zero W; }
    mode c { zero W; }
    derive a = dd[A](p);
    derive a_b = dd[A](p);
}

fn main() {}
