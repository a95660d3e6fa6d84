// An unknown option after the model file: the error points at the option.
dtilde_macros::kernels!(file = "models/arm.dtl", bogus);

fn main() {}
