//! A parser from text to [`Expr`], with errors that give the position and what was
//! expected.
//!
//! Grammar (usual precedence, `^` right-associative and binding tighter than unary minus,
//! so `-x^2 = -(x^2)`):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          exponent: an integer constant, or 0.5 (sqrt)
//! primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! Functions: `sqrt sin cos tan exp ln log atan2`; the constant `pi`. Which names are
//! symbols is decided by the caller ([`parse_with`]); [`parse`] accepts any name.
//!
//! ```
//! use chaplygin_expr::parse::{parse, ParseError};
//! let e = parse("(R - sqrt(x1^2 + x2^2))^2 + x3^2 - r^2").unwrap();
//! assert_eq!(e.symbols(), ["R", "r", "x1", "x2", "x3"]);
//! let err = parse("x1 + * 2").unwrap_err();
//! assert_eq!(err, ParseError::Unexpected { position: 5, expected: "a number, a name or '('", found: "'*'".into() });
//! ```

use crate::Real;
use crate::expr::Expr;
use thiserror::Error;

/// A parse error; `position` is the 0-based character offset in the input.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParseError {
    /// A token other than the one the grammar allows here.
    #[error("at position {position}: expected {expected}, found {found}")]
    Unexpected {
        /// Character offset.
        position: usize,
        /// What the grammar allows here.
        expected: &'static str,
        /// What was found (`end of input` at the end).
        found: String,
    },
    /// A name that is neither a symbol of the system, a parameter, nor a function.
    #[error("at position {position}: unknown symbol `{name}` (known: {known})")]
    UnknownSymbol {
        /// Character offset.
        position: usize,
        /// The name.
        name: String,
        /// The names that are allowed here, comma separated.
        known: String,
    },
    /// A function called with the wrong number of arguments.
    #[error("at position {position}: `{function}` takes {expected} argument(s), got {found}")]
    Arity {
        /// Character offset of the function name.
        position: usize,
        /// The function.
        function: String,
        /// Its arity.
        expected: usize,
        /// Arguments given.
        found: usize,
    },
    /// An exponent that is not an integer constant.
    #[error(
        "at position {position}: expected an integer constant exponent (or 0.5, the square root), found `{found}`"
    )]
    Exponent {
        /// Character offset of the exponent.
        position: usize,
        /// The exponent as parsed.
        found: String,
    },
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
    End,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number {v}"),
        Tok::Name(n) => format!("name `{n}`"),
        Tok::Op(c) => format!("'{c}'"),
        Tok::End => "end of input".into(),
    }
}

fn lex(text: &str) -> Result<Vec<(usize, Tok)>, ParseError> {
    let chars: Vec<char> = text.chars().collect();
    let at = |k: usize| chars.get(k).copied();
    // The first offset at or after `from` whose character fails `keep` (or the end).
    let run = |from: usize, keep: fn(char) -> bool| {
        from + chars.iter().skip(from).take_while(|&&c| keep(c)).count()
    };
    let text_of = |from: usize, to: usize| -> String {
        chars
            .iter()
            .skip(from)
            .take(to.saturating_sub(from))
            .collect()
    };
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(c) = at(i) {
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && at(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            i = run(i, |d| d.is_ascii_digit() || d == '.');
            if matches!(at(i), Some('e' | 'E')) {
                let mut j = i + 1;
                if matches!(at(j), Some('+' | '-')) {
                    j += 1;
                }
                if at(j).is_some_and(|d| d.is_ascii_digit()) {
                    i = run(j, |d| d.is_ascii_digit());
                }
            }
            let s = text_of(start, i);
            let v = s.parse::<f64>().map_err(|_| ParseError::Unexpected {
                position: start,
                expected: "a number",
                found: format!("`{s}`"),
            })?;
            // A literal beyond the range of f64 (`1e330`) would be read as infinity and
            // printed back as the name `inf`: refused, like JSON refuses `1e400`.
            if !v.is_finite() {
                return Err(ParseError::Unexpected {
                    position: start,
                    expected: "a number within the range of f64",
                    found: format!("`{s}`"),
                });
            }
            out.push((start, Tok::Num(v)));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            i = run(i, |d| d.is_alphanumeric() || d == '_');
            out.push((start, Tok::Name(text_of(start, i))));
        } else if "+-*/^(),".contains(c) {
            out.push((i, Tok::Op(c)));
            i += 1;
        } else {
            return Err(ParseError::Unexpected {
                position: i,
                expected: "a number, a name, an operator or a parenthesis",
                found: format!("'{c}'"),
            });
        }
    }
    out.push((chars.len(), Tok::End));
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(usize, Tok)>,
    at: usize,
    resolve: &'a dyn Fn(&str) -> Option<Expr>,
    known: &'a dyn Fn() -> String,
}

impl Parser<'_> {
    /// The current token; past the end, the final `End` (which [`lex`] always pushes).
    fn peek(&self) -> &(usize, Tok) {
        const END: &(usize, Tok) = &(0, Tok::End);
        self.toks.get(self.at).or(self.toks.last()).unwrap_or(END)
    }
    fn bump(&mut self) -> (usize, Tok) {
        let t = self.peek().clone();
        self.at += 1;
        t
    }
    fn expect(&mut self, c: char, expected: &'static str) -> Result<(), ParseError> {
        let (position, t) = self.bump();
        if t == Tok::Op(c) {
            Ok(())
        } else {
            Err(ParseError::Unexpected {
                position,
                expected,
                found: describe(&t),
            })
        }
    }

    fn expr(&mut self) -> Result<Expr, ParseError> {
        let mut e = self.term()?;
        loop {
            match self.peek().1 {
                Tok::Op('+') => {
                    self.bump();
                    e += self.term()?;
                }
                Tok::Op('-') => {
                    self.bump();
                    e -= self.term()?;
                }
                _ => return Ok(e),
            }
        }
    }

    fn term(&mut self) -> Result<Expr, ParseError> {
        let mut e = self.unary()?;
        loop {
            match self.peek().1 {
                Tok::Op('*') => {
                    self.bump();
                    e *= self.unary()?;
                }
                Tok::Op('/') => {
                    self.bump();
                    e /= self.unary()?;
                }
                _ => return Ok(e),
            }
        }
    }

    fn unary(&mut self) -> Result<Expr, ParseError> {
        match self.peek().1 {
            Tok::Op('-') => {
                self.bump();
                Ok(-self.unary()?)
            }
            Tok::Op('+') => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        if self.peek().1 != Tok::Op('^') {
            return Ok(base);
        }
        self.bump();
        let position = self.peek().0;
        let exponent = self.unary()?;
        match exponent.as_const() {
            Some(n) if n == n.trunc() && n.abs() <= f64::from(i32::MAX) => {
                // In range and integral, so the conversion is exact.
                #[allow(clippy::cast_possible_truncation)]
                let n = n as i32;
                Ok(base.powi(n))
            }
            Some(h) if h.to_bits() == 0.5f64.to_bits() => Ok(base.sqrt()),
            _ => Err(ParseError::Exponent {
                position,
                found: exponent.to_string(),
            }),
        }
    }

    fn primary(&mut self) -> Result<Expr, ParseError> {
        let (position, t) = self.bump();
        match t {
            Tok::Num(v) => Ok(Expr::constant(v)),
            Tok::Op('(') => {
                let e = self.expr()?;
                self.expect(')', "')'")?;
                Ok(e)
            }
            Tok::Name(name) => {
                if self.peek().1 == Tok::Op('(') {
                    self.bump();
                    let mut args = vec![self.expr()?];
                    while self.peek().1 == Tok::Op(',') {
                        self.bump();
                        args.push(self.expr()?);
                    }
                    self.expect(')', "',' or ')'")?;
                    return call(&name, position, args);
                }
                if name == "pi" {
                    return Ok(Expr::constant(std::f64::consts::PI));
                }
                (self.resolve)(&name).ok_or_else(|| ParseError::UnknownSymbol {
                    position,
                    name,
                    known: (self.known)(),
                })
            }
            other => Err(ParseError::Unexpected {
                position,
                expected: "a number, a name or '('",
                found: describe(&other),
            }),
        }
    }
}

fn call(name: &str, position: usize, mut args: Vec<Expr>) -> Result<Expr, ParseError> {
    let arity = match name {
        "atan2" => 2,
        "sqrt" | "sin" | "cos" | "tan" | "exp" | "ln" | "log" => 1,
        _ => {
            return Err(ParseError::UnknownSymbol {
                position,
                name: name.into(),
                known: "functions sqrt, sin, cos, tan, exp, ln, log, atan2".into(),
            });
        }
    };
    if args.len() != arity {
        return Err(ParseError::Arity {
            position,
            function: name.into(),
            expected: arity,
            found: args.len(),
        });
    }
    let b = args.pop().unwrap_or_else(Expr::zero_const);
    Ok(match name {
        "atan2" => {
            let a = args.pop().unwrap_or_else(Expr::zero_const);
            a.atan2(b)
        }
        "sqrt" => b.sqrt(),
        "sin" => b.sin(),
        "cos" => b.cos(),
        "tan" => b.clone().sin() / b.cos(),
        "exp" => b.exp(),
        _ => b.ln(),
    })
}

impl Expr {
    fn zero_const() -> Expr {
        Expr::constant(0.0)
    }
}

/// Parses `text`, treating every name that is not a function as a symbol.
pub fn parse(text: &str) -> Result<Expr, ParseError> {
    parse_with(text, &|name| Some(Expr::symbol(name)), &String::new)
}

/// Parses `text`, resolving names with `resolve` (`None`: an unknown symbol, reported
/// with the list `known()` of allowed names).
pub fn parse_with(
    text: &str,
    resolve: &dyn Fn(&str) -> Option<Expr>,
    known: &dyn Fn() -> String,
) -> Result<Expr, ParseError> {
    let toks = lex(text)?;
    let mut p = Parser {
        toks,
        at: 0,
        resolve,
        known,
    };
    let e = p.expr()?;
    let (position, t) = p.bump();
    if t != Tok::End {
        return Err(ParseError::Unexpected {
            position,
            expected: "an operator or end of input",
            found: describe(&t),
        });
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_the_printer() {
        for text in [
            "(R - sqrt(x1^2 + x2^2))^2 + x3^2 - r^2",
            "-x^2 + atan2(y, x)*exp(-y)/(1 + x)",
            "x^(-3) - 2.5e-3*sin(x - y)",
        ] {
            let e = parse(text).unwrap_or_else(|_| Expr::constant(f64::NAN));
            let again = parse(&e.to_string()).unwrap_or_else(|_| Expr::constant(f64::NAN));
            assert_eq!(e, again, "{text} -> {e}");
        }
        assert_eq!(parse("-x^2").map(|e| e.to_string()), Ok("-x^2".to_string()));
    }

    #[test]
    fn errors_give_position_and_expectation() {
        assert_eq!(
            parse("sin(x"),
            Err(ParseError::Unexpected {
                position: 5,
                expected: "',' or ')'",
                found: "end of input".into()
            })
        );
        assert_eq!(
            parse("x y"),
            Err(ParseError::Unexpected {
                position: 2,
                expected: "an operator or end of input",
                found: "name `y`".into()
            })
        );
        assert!(matches!(
            parse("x^y"),
            Err(ParseError::Exponent { position: 2, .. })
        ));
        assert!(matches!(
            parse("atan2(x)"),
            Err(ParseError::Arity {
                position: 0,
                expected: 2,
                found: 1,
                ..
            })
        ));
        assert!(matches!(
            parse("x $ 2"),
            Err(ParseError::Unexpected { position: 2, .. })
        ));
        let known = || "x, y".to_string();
        let only_xy = |n: &str| (n == "x" || n == "y").then(|| Expr::symbol(n));
        assert_eq!(
            parse_with("x + z", &only_xy, &known),
            Err(ParseError::UnknownSymbol {
                position: 4,
                name: "z".into(),
                known: "x, y".into()
            })
        );
    }
}
