"""Time signatures: ``"3/4"``-style meters, with 6/8 as compound duple (two dotted-quarter beats per bar).

One parser for every place that takes a meter (CLI ``--meter``, gestures, beat tracking), so that an int N
means N/4 everywhere and 6/8 means two beats of three eighths everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

from ictus.errors import ParameterError

#: The meters ictus estimates from audio and has built-in gestures for.
KNOWN_METERS = ("2/4", "3/4", "4/4", "6/8")


@dataclass(frozen=True)
class TimeSignature:
    """A time signature.

    Parameters
    ----------
    numerator, denominator : int
        As written: 3/4, 6/8 …

    Examples
    --------
    >>> TimeSignature(6, 8).beats, TimeSignature(6, 8).subdivision, TimeSignature(3, 4).beats
    (2, 3, 3)
    """

    numerator: int
    denominator: int = 4

    def __post_init__(self) -> None:
        if not (1 <= self.numerator <= 16) or self.denominator not in (2, 4, 8, 16):
            raise ParameterError(
                f"time signature {self.numerator}/{self.denominator} is not supported; use N/4 (1-16) or 6/8"
            )

    @property
    def compound(self) -> bool:
        """6/8, 9/8, 12/8: the beat is a dotted note of three subdivisions."""
        return self.denominator == 8 and self.numerator % 3 == 0 and self.numerator > 3

    @property
    def beats(self) -> int:
        """Beats per bar as conducted: 2 for 6/8, the numerator otherwise."""
        return self.numerator // 3 if self.compound else self.numerator

    @property
    def subdivision(self) -> int:
        """Subdivisions per beat: 3 in compound meters, 2 otherwise."""
        return 3 if self.compound else 2

    @property
    def label(self) -> str:
        return f"{self.numerator}/{self.denominator}"

    def __str__(self) -> str:
        return self.label


def parse_meter(value: str | int | TimeSignature, *, name: str = "meter") -> TimeSignature:
    """``"3/4"``, ``"6/8"``, ``"4"`` or ``4`` (= 4/4) → :class:`TimeSignature`; only the :data:`KNOWN_METERS`.

    An int N (or ``"N"``) means N/4. 5/4, 7/8, 3/0, 4/4/4, 1 … are refused: ictus has no pattern to conduct them.

    Raises
    ------
    ParameterError
        Anything else, naming ``name`` and the accepted forms.

    Examples
    --------
    >>> parse_meter("6/8").label, parse_meter(3).label, parse_meter(" 2/4 ").beats
    ('6/8', '3/4', 2)
    >>> parse_meter("5/4", name="--meter")
    Traceback (most recent call last):
    ...
    ictus.errors.ParameterError: --meter must be 2/4, 3/4, 4/4 or 6/8 (an integer N means N/4), got '5/4'
    """
    if isinstance(value, TimeSignature):
        return value
    if isinstance(value, bool):
        text = None
    elif isinstance(value, int):
        text = f"{int(value)}/4"
    elif isinstance(value, str):
        text = value.strip().replace(" ", "")
        text = f"{text}/4" if text.isdigit() else text
    else:
        text = None
    if text not in KNOWN_METERS:
        raise ParameterError(
            f"{name} must be {', '.join(KNOWN_METERS[:-1])} or {KNOWN_METERS[-1]} (an integer N means N/4), "
            f"got {value!r}"
        )
    top, bottom = text.split("/")
    return TimeSignature(int(top), int(bottom))


def meter_for_beats(beats_per_bar: int, *, compound: bool = False) -> TimeSignature:
    """The time signature of ``beats_per_bar`` beats: N/4, or (N·3)/8 when ``compound``."""
    return TimeSignature(3 * beats_per_bar, 8) if compound else TimeSignature(beats_per_bar, 4)
