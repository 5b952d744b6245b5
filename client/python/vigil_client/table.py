# The trial table (core/trial_table.h: one row per trial, every parameter
# and outcome; `vigil export`'s CSV) as a pandas DataFrame with typed
# columns, so that analysis code never converts text by hand.
#
# Types: the columns core/trial_table.h names and the trial parameters of
# core/trial_params.cc have fixed types (below: the integer ones int64, so
# that a real-valued parameter is float64 in every table, even where a
# sweep's values happen to be whole). Any other column (a parameter added
# since) is typed by its values: all "true"/"false" is bool, all numbers
# float64, else text.
# comm_range is float64 metres with "global" as inf; seed is uint64 (seeds
# use all 64 bits); node_idleness stays the ';'-separated text the CSV holds,
# as do robot_role_switches and robot_search_steps. The role columns read an
# empty field (a line stored before them) as a static trial's (EMPTY_MEANS).
# pandas is imported only here, when a table is read.
import io

# Column -> dtype of the columns every table has; the rest are inferred.
FIXED_TYPES = {
    "map": "str", "n": "int64", "k": "int64", "algorithm": "str", "comm_range": "range", "pm": "bool",
    "source": "str", "repeat": "int64", "seed": "uint64", "idleness": "float64", "ttf": "int64",
    "found": "bool", "index": "int64", "onset": "int64", "found_step": "Int64", "found_by": "str",
    "max_idleness": "float64", "search_steps": "int64", "node_idleness": "str", "map_sha256": "str",
    # patrolling_sim's patrol metrics (after map_sha256; empty in lines stored before them).
    "visit_idleness": "float64", "visit_idleness_worst": "float64", "visit_idleness_sd": "float64",
    "visit_idleness_max": "float64", "interference": "Int64", "interference_distance": "float64",
    # Trial parameters that are not real numbers (core/trial_params.cc).
    "steps": "int64", "pso_period": "int64", "ecoli_period": "int64", "onset_min": "int64", "onset_max": "int64",
    "idleness_from": "int64", "patrol": "str", "sebs_global": "bool", "stand_still": "str",
    "ecoli_first_heading": "str", "return_target": "str",
    # The role policy, its parameters and what it did (after the patrol
    # metrics); the per-robot ones stay ';'-separated text like node_idleness.
    "roles": "str", "give_up_after": "int64", "recruit_rssi": "float64", "recruit_cap": "int64",
    "threshold_signal": "float64", "threshold_idleness": "float64", "stimulus_rssi_from": "float64",
    "stimulus_idleness_from": "float64", "threshold_learning": "float64", "role_period": "int64",
    "role_switches": "int64", "robot_role_switches": "str", "robot_search_steps": "str",
}

# What an empty field of these columns means: a line stored before the role
# columns is a static trial, run with the role parameters' defaults
# (core/trial_params.h) and no role change.
EMPTY_MEANS = {
    "roles": "static", "give_up_after": "300", "recruit_rssi": "-50", "recruit_cap": "4",
    "threshold_signal": "30", "threshold_idleness": "300", "stimulus_rssi_from": "-90",
    "stimulus_idleness_from": "0", "threshold_learning": "0.1", "role_period": "10", "role_switches": "0",
}


def _bool(values, column):
    bad = ~values.isin(["true", "false"])
    if bad.any():
        raise ValueError(f"column '{column}': {values[bad].iloc[0]!r} is not true or false")
    return values == "true"


def _typed(pd, values, column, kind):
    if kind == "str":
        return values
    if kind == "bool":
        return _bool(values, column)
    if kind == "range":  # metres, or "global": an unlimited range
        out = pd.to_numeric(values.where(values != "global", "inf"), errors="coerce")
        if out.isna().any():
            raise ValueError(f"column '{column}': {values[out.isna()].iloc[0]!r} is not metres or 'global'")
        return out.astype("float64")
    if kind == "uint64":
        try:
            return values.map(int).astype("uint64")
        except (ValueError, OverflowError) as e:
            raise ValueError(f"column '{column}': not an unsigned 64-bit integer ({e})") from None
    numbers = pd.to_numeric(values.where(values != "", None), errors="coerce")
    bad = numbers.isna() & (values != "")
    if bad.any():
        raise ValueError(f"column '{column}': {values[bad].iloc[0]!r} is not a number")
    if kind == "Int64":
        return numbers.astype("Int64")
    if kind == "int64":
        if numbers.isna().any():
            raise ValueError(f"column '{column}': empty in row {int(numbers.isna().values.argmax())}")
        return numbers.astype("int64")
    return numbers.astype("float64")


def _inferred_kind(pd, values):
    present = values[values != ""]
    if len(present) == 0:
        return "str"
    if len(present) == len(values) and present.isin(["true", "false"]).all():
        return "bool"
    if pd.to_numeric(present, errors="coerce").isna().any():
        return "str"
    return "float64"


def read_trial_table(source, columns=None):
    """A DataFrame of a trial CSV: `source` is a path, bytes or text, or a
    binary file object; `columns` keeps only those (in the file's order),
    e.g. to leave out the long node_idleness of a big sweep. Raises
    ValueError naming the column of a bad value."""
    import pandas as pd

    if isinstance(source, (bytes, bytearray)):
        source = io.BytesIO(source)
    elif isinstance(source, str) and "\n" in source:
        source = io.StringIO(source)
    # Everything as text first: pandas' own guesses would read a seed past
    # 2^63 as float and "global" would turn comm_range into text.
    raw = pd.read_csv(source, dtype=str, keep_default_na=False, na_filter=False,
                      usecols=None if columns is None else list(columns))
    out = {}
    for column in raw.columns:
        values = raw[column]
        if column in EMPTY_MEANS:
            values = values.where(values != "", EMPTY_MEANS[column])
        kind = FIXED_TYPES.get(column) or _inferred_kind(pd, values)
        out[column] = _typed(pd, values, column, kind)
    return pd.DataFrame(out, index=raw.index)
