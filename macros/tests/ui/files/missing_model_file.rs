// A model file that does not exist: the error points at its path.
dtilde_macros::kernels!(file = "tests/ui/no_such_model.dtl");

fn main() {}
