//! Regression tests for findings of the `expr` fuzz target (docs/reliability.md).

use chaplygin_expr::parse::{ParseError, parse};

fn value(e: &chaplygin_expr::Expr) -> f64 {
    e.eval(&|_| Some(0.5)).unwrap_or(f64::NAN)
}

/// Finding expr-1: the literal `1e330` was read as infinity, printed as `inf` and read
/// back as a symbol `inf`. It is refused where it is read, with its position.
#[test]
fn literal_beyond_f64_is_refused() {
    assert_eq!(
        parse("2*1e330"),
        Err(ParseError::Unexpected {
            position: 2,
            expected: "a number within the range of f64",
            found: "`1e330`".into()
        })
    );
    assert!(parse("1.7976931348623157e308").is_ok());
}

/// Finding expr-2: a constant folded to infinity or NaN (`1e308*1e308`) printed as
/// `inf` / `NaN`, which reads back as a symbol. It prints as an expression that folds
/// back to the same constant.
#[test]
fn non_finite_constants_print_back_to_themselves() {
    for (text, printed) in [
        ("1e308*1e308", "(1e308*10)"),
        ("-1e308*1e308", "(-1e308*10)"),
        ("1e308*1e308 - 1e308*1e308", "(1e308*10 - 1e308*10)"),
    ] {
        let e = parse(text).unwrap_or_else(|err| panic!("{text}: {err}"));
        assert_eq!(e.to_string(), printed, "{text}");
        let again = parse(&e.to_string()).unwrap_or_else(|err| panic!("{e}: {err}"));
        let (a, b) = (value(&e), value(&again));
        assert!(
            again.as_const().is_some(),
            "{text}: {again} is not a constant"
        );
        assert!(a == b || (a.is_nan() && b.is_nan()), "{text}: {a} vs {b}");
    }
    // inside a larger expression the value survives printing too
    let e = parse("x*1e308*1e308 + y").unwrap_or_else(|err| panic!("{err}"));
    let again = parse(&e.to_string()).unwrap_or_else(|err| panic!("{e}: {err}"));
    assert_eq!(
        value(&e).to_bits(),
        value(&again).to_bits(),
        "{e} vs {again}"
    );
}
