"""Names and text in generated C: what may be an identifier, what a comment says.

:func:`~zdcontrol.digital.export_c` puts three kinds of user text into C:

- **identifiers it keeps**: the prefix of every generated name and file
  (``name=``) and the fields of the parameter struct (the model's parameter
  names, so that a board sets ``p.K_s``). They must be plain C identifiers
  (:func:`check_c_name`): ASCII letters, digits and ``_``, not starting with
  a digit or ``_`` (reserved to the implementation at file scope), not a C
  or C++ keyword, not a macro the C library or the compiler may define
  (``NAN``, ``M_PI``, ``errno``, ``linux``...).
- **names it renames**: the locals of the plant's states, the references
  and the parameters get private names (``zdv<k>_<name>``,
  :func:`~zdcontrol.symbolic.names.private_symbols`), so a state called
  ``p``, ``x``, ``u``, ``state`` or ``fabs`` cannot collide with the
  generated code or the math library.
- **text in comments** (the controller's and the plant's names, the law):
  escaped by :func:`c_comment`, which leaves no way out of a ``/* ... */``
  comment.
"""

from __future__ import annotations

import re

from ..exceptions import ArgumentError, ArgumentTypeError

__all__ = ["C_KEYWORDS", "C_PREFIX", "C_RESERVED", "c_comment", "check_c_name"]

#: The prefix of the private names of user symbols in generated C.
C_PREFIX = "zdv"

#: The keywords of C (C89 to C23) and C++, refused as identifiers.
C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern
    float for goto if inline int long register restrict return short signed
    sizeof static struct switch typedef union unsigned void volatile while
    _Alignas _Alignof _Atomic _BitInt _Bool _Complex _Decimal128 _Decimal32
    _Decimal64 _Generic _Imaginary _Noreturn _Static_assert _Thread_local
    alignas alignof bool constexpr false nullptr static_assert thread_local
    true typeof typeof_unqual
    and and_eq asm bitand bitor catch char8_t char16_t char32_t class co_await
    co_return co_yield compl concept const_cast consteval constinit decltype
    delete dynamic_cast explicit export friend module mutable namespace new
    noexcept not not_eq operator or or_eq private protected public
    reinterpret_cast requires static_cast template this throw try typeid
    typename using virtual wchar_t xor xor_eq""".split()
)

#: Object-like macros that ``<math.h>``, ``<stddef.h>``, ``<errno.h>``,
#: ``<stdbool.h>``, ``<stdio.h>`` or the compiler (GNU modes) may define: as
#: a struct field they would be replaced by the preprocessor.
C_RESERVED = frozenset(
    """NULL EOF errno EDOM ERANGE EILSEQ INFINITY NAN HUGE_VAL HUGE_VALF
    HUGE_VALL FP_INFINITE FP_NAN FP_NORMAL FP_SUBNORMAL FP_ZERO FP_FAST_FMA
    FP_FAST_FMAF FP_FAST_FMAL FP_ILOGB0 FP_ILOGBNAN MATH_ERRNO MATH_ERREXCEPT
    math_errhandling M_E M_LOG2E M_LOG10E M_LN2 M_LN10 M_PI M_PI_2 M_PI_4
    M_1_PI M_2_PI M_2_SQRTPI M_SQRT2 M_SQRT1_2 stdin stdout stderr BUFSIZ
    FILENAME_MAX FOPEN_MAX SEEK_CUR SEEK_END SEEK_SET TMP_MAX L_tmpnam
    EXIT_FAILURE EXIT_SUCCESS RAND_MAX MB_CUR_MAX offsetof
    linux unix i386 __linux__ __unix__""".split()
)

_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

#: Longest identifier accepted: 63 characters are significant in C99 (for
#: the prefix, ``_default_params`` is added).
MAX_C_NAME = 48


def check_c_name(name, what: str) -> str:
    """Check a name that generated C keeps as an identifier.

    Parameters
    ----------
    name : str
        The name.
    what : str
        What it names, for the messages.

    Returns
    -------
    str
        ``name``.

    Raises
    ------
    ArgumentTypeError
        If ``name`` is not a str.
    ArgumentError
        For anything but an ASCII C identifier of at most :data:`MAX_C_NAME`
        characters that starts with a letter and is neither a C/C++ keyword
        nor a macro the C library may define (:data:`C_KEYWORDS`,
        :data:`C_RESERVED`).

    Examples
    --------
    >>> check_c_name("fj_zd", "name")
    'fj_zd'
    >>> check_c_name("x*/ #include", "name")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: name 'x*/ #include' is not usable as a C ...
    """
    if not isinstance(name, str):
        raise ArgumentTypeError(f"{what} must be a string, got {type(name).__name__}")
    shown = repr(name[:60])
    if not _IDENT.match(name) or len(name) > MAX_C_NAME:
        raise ArgumentError(
            f"{what} {shown} is not usable as a C identifier (ASCII letters, "
            f"digits and '_', starting with a letter, at most {MAX_C_NAME} "
            "characters); choose another"
        )
    if name in C_KEYWORDS or name in C_RESERVED:
        kind = "a C or C++ keyword" if name in C_KEYWORDS else "a C library macro"
        raise ArgumentError(
            f"{what} {shown} is not usable as a C identifier: it is {kind}; "
            "choose another"
        )
    return name


#: Characters a comment keeps as they are: printable ASCII but the backslash
#: (line splices) and the question mark (trigraphs such as ??/).
_PLAIN = frozenset(chr(c) for c in range(0x20, 0x7F)) - {"\\", "?"}


def c_comment(text: str) -> str:
    """``text`` made safe inside a C block comment, on one line.

    Every character outside printable ASCII, and ``\\`` and ``?``, is written
    as ``<U+XXXX>``; ``*/`` and ``/*`` are broken with a space, and so are a
    leading ``/`` and a trailing ``*`` (which would join the comment's own
    ``*`` and ``/`` around the text).

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> c_comment("zd */ int evil; /* ??/")
    'zd * / int evil; / * <U+003F><U+003F>/'
    >>> c_comment("line\\u2028break")
    'line<U+2028>break'
    """
    out = "".join(c if c in _PLAIN else f"<U+{ord(c):04X}>" for c in str(text))
    out = out.replace("*/", "* /").replace("/*", "/ *")
    if out.startswith("/"):
        out = " " + out
    if out.endswith("*"):
        out += " "
    return out
