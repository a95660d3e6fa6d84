// Two equations of one name: the error points at the second name.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    derive acc = dd[A](p);
    derive acc = d[A](p);
}

fn main() {}
