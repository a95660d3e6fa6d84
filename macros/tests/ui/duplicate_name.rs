// A scalar with the name of a vector: the error points at the second name.
dtilde_macros::kernels! {
    frame A;
    vector p moves in A;
    scalar p;
    derive acc = dd[A](p);
}

fn main() {}
