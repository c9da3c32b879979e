"""Every table the CLI prints, laid out to fit the terminal with each cell whole.

rich shrinks a table that is wider than the console by cutting cells ("97.5% (117/12…",
"kg-hybr…"). :func:`print_table` measures the cells first and picks the first layout
that fits ``console.width``:

1. the table as it is;
2. the same table with headers wrapped at their spaces (a cell never wraps, except in a
   ``wrap`` column: prose);
3. the columns split over several tables, each repeating the first (key) column;
4. one block per row, a ``header: value`` line per cell (a very narrow terminal).

A cell is cut in no layout: only a prose value longer than the whole line folds. A command
that fills its table row by row builds a :class:`Rows` (``add_row`` as on a rich table),
:func:`key_values` for ``name, value`` rows, and prints it with :func:`print_rows`.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, field

from rich.console import Console
from rich.table import Table
from rich.text import Text

from kgp.cli import _common


def _text(cell: str, wrap: bool) -> Text:
    text = Text.from_markup(cell) if isinstance(cell, str) else cell
    text.no_wrap, text.overflow = not wrap, "fold"
    return text


def _widths(texts: Sequence[Text], wrap: bool) -> tuple[int, int]:
    """(narrowest, natural) width of a column: its longest word when it may wrap, else its longest line."""
    natural = max((t.cell_len for t in texts), default=0)
    if not wrap:
        return natural, natural
    return max((len(word) for t in texts for word in t.plain.split()), default=0), natural


def _outer(columns: int) -> int:
    """The width a table's edges, separators and cell padding take (rich's default box, padding 1)."""
    return 3 * columns + 1


def _lines(text: Text, width: int) -> int:
    """Lines ``text`` takes wrapped at its spaces within ``width`` (greedy, as rich wraps)."""
    lines, used = 1, 0
    for word in text.plain.split():
        if used and used + 1 + len(word) > width:
            lines, used = lines + 1, len(word)
        else:
            used += bool(used) + len(word)
    return lines


def _fit(wrapping: list[list[Text]], lows: list[int], highs: list[int], width: int) -> list[int]:
    """Column widths from ``lows`` toward ``highs`` within ``width`` (the edges left out): each spare column
    goes to the column whose wrapping texts (its header, its prose cells) take the most lines."""
    widths, spare = list(lows), width - sum(lows)
    while spare > 0:
        lines = [max((_lines(t, w) for t in texts), default=1) if w < high else 0
                 for texts, w, high in zip(wrapping, widths, highs)]
        most = max(range(len(widths)), key=lambda k: lines[k])
        if lines[most] <= 1:
            break
        widths[most] += 1
        spare -= 1
    return widths


def _groups(lows: list[int], width: int) -> list[list[int]] | None:
    """Column indices per table, each starting with the key column 0, packed to fit ``width``; None when even
    the key column and one other do not fit beside each other."""
    groups: list[list[int]] = []
    for index in range(1, len(lows)):
        if groups and sum(lows[i] for i in groups[-1]) + lows[index] + _outer(len(groups[-1]) + 1) <= width:
            groups[-1].append(index)
        elif lows[0] + lows[index] + _outer(2) <= width:
            groups.append([0, index])
        else:
            return None
    return groups or [[0]]


def print_table(title: str, header: Sequence[str], rows: Sequence[Sequence[str]], *, left: Collection[int] = (0,),
                wrap: Collection[int] = (), show_header: bool = True, console: Console | None = None) -> None:
    """Print a table of ``header`` and ``rows`` (cells: text with rich markup) within the console's width.

    Args:
        left: indices of the columns justified left (the others right: numbers).
        wrap: indices of prose columns, whose cells may wrap at their spaces.
        show_header: False for a table of ``name, value`` rows.
    """
    console = console or _common.console  # looked up now: the one kgp's start-up built
    width = console.width
    columns = [[_text(h, True)] * show_header + [_text(r[i], i in wrap) for r in rows] for i, h in enumerate(header)]
    measured = [_widths(c[:1], True) if show_header else (0, 0) for c in columns]
    cells = [_widths(c[int(show_header):], i in wrap) for i, c in enumerate(columns)]
    lows = [max(h[0], c[0]) for h, c in zip(measured, cells)]
    highs = [max(h[1], c[1]) for h, c in zip(measured, cells)]
    n = len(header)
    comfortable = [min(high, max(low, -(-high // 2))) for low, high in zip(lows, highs)]  # a header in 2 lines
    every, fits = [list(range(n))], (lambda sizes: sum(sizes) + _outer(n) <= width)
    natural = fits(highs)  # as it is
    if natural or fits(comfortable):
        groups = every
    else:  # split, or None: blocks
        groups = _groups(comfortable, width) or (every if fits(lows) else _groups(lows, width))
    if groups is None:
        _print_blocks(title, header, columns, show_header, console)
        return
    wrapping = [c[:int(show_header)] + (c[int(show_header):] if i in wrap else []) for i, c in enumerate(columns)]
    for number, group in enumerate(groups):
        widths = _fit([wrapping[i] for i in group], [lows[i] for i in group], [highs[i] for i in group],
                      width - _outer(len(group)))
        table = Table(title=title if number == 0 else None, show_header=show_header)
        for i, w in zip(group, widths):
            table.add_column(columns[i][0].copy() if show_header else "", justify="left" if i in left else "right",
                             width=None if natural else w)
        for r in range(int(show_header), len(columns[0])):
            table.add_row(*(columns[i][r].copy() for i in group))
        console.print(table)


def _print_blocks(title: str, header: Sequence[str], columns: list[list[Text]], show_header: bool,
                  console: Console) -> None:
    """The narrowest layout: the title, then per row its key and one ``header: value`` line per other cell."""
    console.print(Text(title, style="italic"), overflow="fold")
    for r in range(int(show_header), len(columns[0])):
        key = columns[0][r]
        if len(columns) == 1 or not show_header:
            values = [columns[i][r] for i in range(1, len(columns))]
            line = Text.assemble(key.copy(), ": " if values else "", *(v.copy() for v in values))
            console.print(line, overflow="fold")
            continue
        console.print(key.copy(), style="bold", overflow="fold")
        for i in range(1, len(columns)):
            name, value = Text.from_markup(f"  {header[i]}:"), columns[i][r]
            if name.cell_len + 1 + value.cell_len <= console.width:
                console.print(Text.assemble(name, " ", value.copy()), overflow="fold")
            else:  # the value on a line of its own
                console.print(name, overflow="fold")
                console.print(Text.assemble("    ", value.copy()), overflow="fold")


@dataclass
class Rows:
    """A table being filled: :func:`print_table`'s arguments, rows added one by one."""

    title: str
    header: Sequence[str]
    show_header: bool = True
    #: Indices of the columns justified left, and of the prose columns (see :func:`print_table`).
    left: Collection[int] = (0,)
    wrap: Collection[int] = ()
    rows: list[Sequence[str]] = field(default_factory=list)

    def add_row(self, *cells: str) -> None:
        self.rows.append(cells)


def key_values(title: str, header: Sequence[str] | None = None) -> Rows:
    """``name, value`` rows (values are prose: they may wrap), with ``header`` or none; values justified
    left without a header (a record), right under one (a column of figures)."""
    if header is None:
        return Rows(title, ("", ""), show_header=False, left=(0, 1), wrap=(1,))
    return Rows(title, header, wrap=(1,))


def print_rows(table: Rows, console: Console | None = None) -> None:
    """Print ``table`` with :func:`print_table`."""
    print_table(table.title, table.header, table.rows, left=table.left, wrap=table.wrap, show_header=table.show_header,
                console=console)
