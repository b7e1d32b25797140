"""The study's dataset read with duckdb in bounded memory: counts and the order statistics the report prints
(:class:`StudyQuery`; the rules are in :mod:`irb_drake.montecarlo.report`)."""

from __future__ import annotations

import contextlib
import errno
import math
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

from irb_drake.errors import first_line
from irb_drake.montecarlo.dataset_schema import PARTITION
from irb_drake.montecarlo.statistics import quantile_ranks

#: What duckdb may hold in memory while it reads the dataset.
MEMORY_LIMIT = "512MB"
#: A group of at most this many values is ranked by duckdb's ``quantile_disc``, which holds them all (8 bytes
#: each); a larger one by counting its values in buckets (:meth:`StudyQuery.select`), which holds at most this many.
EXACT_GROUP_VALUES = 1 << 24
#: Buckets of one counting pass of :meth:`StudyQuery.select`.
SELECTION_BUCKETS = 4096
#: The dataset's columns the report reads.
REPORT_COLUMNS = (
    PARTITION,
    "engine",
    "kind",
    "run",
    "target_reachable",
    "duration_s",
    "final_translation_error_m",
    "peak_speed_fraction",
    "time_saturated_s",
    "time_singular_s",
    "min_sigma6",
    "estimate_misses",
    "faulted",
)


def sql_literal(value: str) -> str:
    """``value`` as an SQL string literal."""
    return "'" + str(value).replace("'", "''") + "'"


class StudyQuery:
    """duckdb over the study's Parquet files, in bounded memory: counts and exact order statistics per group."""

    def __init__(self, files: Iterable[Path], scratch: Path):
        import duckdb

        self.files = [str(p) for p in files]
        self.scratch = Path(scratch)
        # a database file in the scratch folder: the columns the report reads are copied in once, in duckdb's own
        # format, and every query after that reads them from there (its buffer manager spills to the folder)
        with self._io_errors():
            self.db = duckdb.connect(
                str(self.scratch / "report.duckdb"),
                config={
                    "memory_limit": MEMORY_LIMIT,
                    "temp_directory": str(scratch),
                    "preserve_insertion_order": False,
                },
            )
        columns = ", ".join(REPORT_COLUMNS)
        if self.files:
            listing = "[" + ", ".join("'" + f.replace("'", "''") + "'" for f in self.files) + "]"
            self.rows(
                f"CREATE TABLE rows AS SELECT {columns} FROM read_parquet({listing}, hive_partitioning = true, "
                f"hive_types = {{'{PARTITION}': VARCHAR}})"
            )
        else:
            empty = ", ".join(f"CAST(NULL AS VARCHAR) AS {name}" for name in REPORT_COLUMNS)
            self.rows(f"CREATE TABLE rows AS SELECT {empty} WHERE false")

    @contextlib.contextmanager
    def _io_errors(self) -> Iterator[None]:
        """duckdb's failures to write its database or spill files (a full temporary folder) as the
        :class:`OSError` they are, naming the folder: one line and exit code 1 on the command line."""
        import duckdb

        try:
            yield
        except (duckdb.IOException, duckdb.TransactionException, duckdb.OutOfMemoryException) as err:
            text = first_line(err)
            code = errno.ENOSPC if "No space left" in text else errno.EIO
            message = os.strerror(code) if code == errno.ENOSPC else f"the report's database failed: {text}"
            raise OSError(code, message, str(self.scratch)) from None

    def rows(self, sql: str, *params) -> list[tuple]:
        with self._io_errors():
            return self.db.execute(sql, list(params)).fetchall()

    def count(self, where: str = "true") -> int:
        return self.rows(f"SELECT count(*) FROM rows WHERE {where}")[0][0]

    def distinct(self, column: str, where: str = "true") -> list:
        return [r[0] for r in self.rows(f"SELECT DISTINCT {column} FROM rows WHERE {where} ORDER BY 1")]

    def order_statistics(
        self, column: str, groups: tuple[str, ...], wanted: dict[tuple, tuple[int, list[int]]], where: str = "true"
    ) -> dict[tuple, dict[int, float]]:
        """The values of 1-based ranks of ``column`` (nulls left out) within each group (a tuple of the ``groups``
        columns' values): ``wanted[group] = (n, ranks)``, n the group's count; ``{group: {rank: value}}``.

        A group of at most :data:`EXACT_GROUP_VALUES` values is one query of :meth:`ranked`, which holds one
        group's values at a time, never the dataset; a larger group goes through :meth:`select`, which holds at
        most that many.
        """
        out: dict[tuple, dict[int, float]] = {}
        for key, (n, ranks) in wanted.items():
            if not ranks:
                continue
            condition = "".join(f" AND {g} = ?" for g in groups)
            if n > EXACT_GROUP_VALUES:
                out[key] = self.select(column, f"({where}){condition}", key, ranks)
            else:
                out[key] = self.ranked(column, f"({where}){condition}", key, n, ranks)
        return out

    def ranked(self, column: str, where: str, params, n: int, ranks: list[int]) -> dict[int, float]:
        """The values of the 1-based ``ranks`` of ``column`` among the ``n`` non-null values of the rows of
        ``where`` (``params`` for its placeholders), in one query of duckdb's ``quantile_disc``, which holds them
        all: the inverted empirical distribution function (rank ``ceil(n f)``, tested), so the fraction
        ``(r - 1/2) / n`` is rank r exactly."""
        (values,) = self.rows(
            f"SELECT quantile_disc({column}, ?::DOUBLE[]) FROM rows WHERE {column} IS NOT NULL AND ({where})",
            [(r - 0.5) / n for r in ranks],
            *params,
        )[0]
        return {r: float(v) for r, v in zip(ranks, values, strict=True)}

    def select(self, column: str, where: str, params, ranks: list[int]) -> dict[int, float]:
        """The values of the 1-based ``ranks`` of ``column`` (nulls left out) in the rows of ``where`` (``params``
        for its placeholders), exactly, holding at most :data:`EXACT_GROUP_VALUES` values.

        One streaming aggregate counts the values in :data:`SELECTION_BUCKETS` equal buckets of their range.  A run
        of consecutive buckets that holds ranks and at most that many values in all is ranked at once
        (:meth:`ranked`); a bucket that holds ranks and more values is counted again the same way, within it.  The
        buckets are kept by the same expression that counted them, so no value changes bucket; a range of one
        value is that value.
        """
        where = f"{column} IS NOT NULL AND ({where})"
        n, lo, hi = self.rows(f"SELECT count(*), min({column}), max({column}) FROM rows WHERE {where}", *params)[0]
        if lo == hi:
            return dict.fromkeys(ranks, float(lo))
        if n <= EXACT_GROUP_VALUES or not math.isfinite(hi - lo):
            return self.ranked(column, where, params, n, ranks)
        scale = SELECTION_BUCKETS / (hi - lo)
        bucket = f"least(floor(({column} - ?) * ?), {SELECTION_BUCKETS - 1})"
        counts = self.rows(
            f"SELECT {bucket} AS b, count(*) FROM rows WHERE {where} GROUP BY b ORDER BY b", lo, scale, *params
        )
        out: dict[int, float] = {}
        run: list = []  # [first bucket, last bucket, values below it, values in it, its ranks]

        def rank_run() -> None:
            if run and run[4]:
                first, last, below, count, wanted = run
                values = self.ranked(
                    column,
                    f"{where} AND {bucket} BETWEEN ? AND ?",
                    [*params, lo, scale, first, last],
                    count,
                    [r - below for r in wanted],
                )
                out.update({r + below: v for r, v in values.items()})
            run.clear()

        pending, below = sorted(ranks), 0
        for b, count in counts:
            mine = [r for r in pending if below < r <= below + count]
            if mine and count > EXACT_GROUP_VALUES:
                rank_run()
                inner = self.select(
                    column, f"{where} AND {bucket} = ?", [*params, lo, scale, b], [r - below for r in mine]
                )
                out.update({r + below: v for r, v in inner.items()})
            elif run and run[3] + count <= EXACT_GROUP_VALUES:
                run[1], run[3] = b, run[3] + count
                run[4].extend(mine)
            else:
                rank_run()
                if mine:
                    run.extend([b, b, below, count, mine])
            below += count
        rank_run()
        return out

    def quantiles(self, column: str, groups: tuple[str, ...], ps: tuple[float, ...], where: str = "true"):
        """Per group: n and, for each p of ``ps``, the quantile and its interval bounds (NaN where none)."""
        keys = ", ".join(groups)
        counts = self.rows(
            f"SELECT {keys + ',' if keys else ''} count({column}) FROM rows WHERE ({where}) "
            f"{'GROUP BY ' + keys if keys else ''}"
        )
        ranks = {tuple(r[:-1]): [quantile_ranks(r[-1], p) for p in ps] for r in counts if r[-1] > 0}
        sizes = {tuple(r[:-1]): r[-1] for r in counts}
        wanted = {key: (sizes[key], sorted({x for triple in rs for x in triple if x})) for key, rs in ranks.items()}
        values = self.order_statistics(column, groups, wanted, where)
        out = {tuple(r[:-1]): (r[-1], [(math.nan,) * 3] * len(ps)) for r in counts}
        for key, rs in ranks.items():
            got = values.get(key, {})
            out[key] = (
                out[key][0],
                [tuple(got[x] if x else math.nan for x in triple) for triple in rs],
            )
        return out
