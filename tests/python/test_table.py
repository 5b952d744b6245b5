# vigil_client.table.read_trial_table on hand-made trial CSVs, and that
# vigil_client imports pandas only when a table is asked for. No server.
import subprocess
import sys
import unittest

import pandas as pd

from vigil_client.table import read_trial_table

HEADER = ("map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,index,onset,found_step,found_by,"
          "max_idleness,search_steps,inertia,c1,pso_period,sebs_global,patrol,new_flag,new_number,new_name,"
          "node_idleness,map_sha256\n")
ROWS = [
    "cumberland,6,2,pso,global,true,open,0,18446744073709551557,80.5,322,false,0,278,,,446,0,0.7,1,5,true,sebs,"
    "true,3,a,1.5;2,ab12\n",
    "cumberland,6,3,ecoli,2.5,false,open,1,7,69.25,45,true,1,255,300,searcher,354,12,0.65,2,7,false,sebs,"
    "false,4,b,3;4.25,ab12\n",
]


class ReadTrialTableTest(unittest.TestCase):
    def test_columns_are_typed(self):
        df = read_trial_table(HEADER + "".join(ROWS))
        self.assertEqual(list(df.columns), HEADER.strip().split(","))
        kinds = {c: str(t) for c, t in df.dtypes.items()}
        self.assertEqual(kinds["n"], "int64")
        self.assertEqual(kinds["seed"], "uint64")
        self.assertEqual(kinds["comm_range"], "float64")
        self.assertEqual(kinds["pm"], "bool")
        self.assertEqual(kinds["found"], "bool")
        self.assertEqual(kinds["found_step"], "Int64")
        self.assertEqual(kinds["found_by"], "object")
        # Parameters: real ones float64 even when the values are whole (c1).
        self.assertEqual(kinds["inertia"], "float64")
        self.assertEqual(kinds["c1"], "float64")
        self.assertEqual(df["c1"].tolist(), [1.0, 2.0])
        self.assertEqual(kinds["pso_period"], "int64")
        self.assertEqual(kinds["sebs_global"], "bool")
        self.assertEqual(kinds["patrol"], "object")
        # Columns vigil_client does not know are typed by their values.
        self.assertEqual(kinds["new_flag"], "bool")
        self.assertEqual(kinds["new_number"], "float64")
        self.assertEqual(kinds["new_name"], "object")
        self.assertEqual(kinds["map_sha256"], "object")
        self.assertEqual(df["comm_range"].tolist(), [float("inf"), 2.5])
        self.assertEqual(int(df["seed"][0]), 18446744073709551557)  # past 2^63, exact
        self.assertIs(df["found_step"][0], pd.NA)
        self.assertEqual(df["found_step"][1], 300)
        self.assertEqual(df["found_by"].tolist(), ["", "searcher"])
        self.assertEqual(df["node_idleness"].tolist(), ["1.5;2", "3;4.25"])
        self.assertEqual(df["pm"].tolist(), [True, False])
        self.assertEqual(df["idleness"].tolist(), [80.5, 69.25])

    def test_role_columns_are_typed_and_empty_reads_as_static(self):
        header = HEADER.strip() + ",roles,give_up_after,recruit_rssi,role_switches,robot_role_switches,robot_search_steps\n"
        rows = [ROWS[0].rstrip("\n") + ",give-up,20,-50,3,2;1;0;0;0;0,400;300;0;0;0;0\n",
                ROWS[1].rstrip("\n") + ",,,,,,\n"]  # stored before the role columns: padded
        df = read_trial_table(header + "".join(rows))
        kinds = {c: str(t) for c, t in df.dtypes.items()}
        self.assertEqual(kinds["roles"], "object")
        self.assertEqual(kinds["give_up_after"], "int64")
        self.assertEqual(kinds["recruit_rssi"], "float64")
        self.assertEqual(kinds["role_switches"], "int64")
        self.assertEqual(kinds["robot_search_steps"], "object")
        self.assertEqual(df["roles"].tolist(), ["give-up", "static"])
        self.assertEqual(df["give_up_after"].tolist(), [20, 300])
        self.assertEqual(df["recruit_rssi"].tolist(), [-50.0, -50.0])
        self.assertEqual(df["role_switches"].tolist(), [3, 0])
        self.assertEqual(df["robot_role_switches"].tolist(), ["2;1;0;0;0;0", ""])
        fields = rows[0].rstrip("\n").split(",")
        fields[header.strip().split(",").index("role_switches")] = "many"
        with self.assertRaises(ValueError) as cm:
            read_trial_table(header + ",".join(fields) + "\n")
        self.assertIn("column 'role_switches': 'many' is not a number", str(cm.exception))

    def test_reads_bytes_and_paths(self):
        import tempfile
        text = HEADER + ROWS[0]
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            f.write(text)
        self.assertTrue(read_trial_table(text.encode()).equals(read_trial_table(f.name)))

    def test_columns_picks_some(self):
        df = read_trial_table(HEADER + "".join(ROWS), columns=["ttf", "k", "comm_range"])
        self.assertEqual(list(df.columns), ["k", "comm_range", "ttf"])
        self.assertEqual(df["comm_range"].tolist(), [float("inf"), 2.5])
        with self.assertRaises(ValueError):
            read_trial_table(HEADER + ROWS[0], columns=["no_such_column"])

    def test_a_bad_value_names_its_column(self):
        for column, value, want in (("ttf", "soon", "column 'ttf': 'soon' is not a number"),
                                    ("pm", "yes", "column 'pm': 'yes' is not true or false"),
                                    ("comm_range", "far", "column 'comm_range': 'far' is not metres or 'global'")):
            fields = ROWS[1].rstrip("\n").split(",")
            fields[HEADER.strip().split(",").index(column)] = value
            with self.assertRaises(ValueError) as cm:
                read_trial_table(HEADER + ",".join(fields) + "\n")
            self.assertIn(want, str(cm.exception))

    def test_an_empty_table_keeps_the_fixed_types(self):
        df = read_trial_table(HEADER)
        self.assertEqual(len(df), 0)
        self.assertEqual(str(df.dtypes["ttf"]), "int64")
        self.assertEqual(str(df.dtypes["found"]), "bool")


class ImportTest(unittest.TestCase):
    def test_pandas_and_optuna_are_imported_only_when_used(self):
        code = ("import sys, vigil_client; c = vigil_client.Client('127.0.0.1:1'); c.close(); "
                "print('pandas' in sys.modules, 'optuna' in sys.modules)")
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(run.stdout.split(), ["False", "False"])


if __name__ == "__main__":
    unittest.main()
