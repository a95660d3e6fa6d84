// A truncation of degree 0: the error points at the degree.
dtilde_macros::kernels! {
    frame A;
    frame B in A turns w;
    vector p fixed in B;
    mode slow { small w degree 0; }
    derive acc = dd[A](p);
}

fn main() {}
