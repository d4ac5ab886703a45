"""peic.envelope: the Monte-Carlo over plant variants runs alike on local threads and on a Dask
cluster (a LocalCluster in this process: the scheduler-address path of a real cluster), and
reports what the runs gave. Quick: 2 variants of the cart-pole, 2 s each."""
import argparse
import os
import sys
import unittest

from peic import envelope  # PYTHONPATH: the build's package (test/apps/extra.cmake)

ARGS = None


class Envelope(unittest.TestCase):
    def setUp(self):
        self.env = envelope
        self.cfg = os.path.join(ARGS.repo, "test", "data", "robots", "cartpole", "eic_physical.yaml")
        self.mjcf = os.path.join(ARGS.repo, "test", "data", "robots", "cartpole", "cartpole.xml")

    def run_envelope(self, **kw):
        return self.env.envelope([{"config": self.cfg}], self.mjcf, "cartpole", variants=2, spread=0.2, rng_seed=3,
                                 bin_dir=ARGS.bin, repo=ARGS.repo, duration=2.5, **kw)

    def test_local_threads_and_a_dask_cluster_give_the_same_envelope(self):
        local = self.run_envelope(workers=2)
        from distributed import Client, LocalCluster
        with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            dask = self.run_envelope(scheduler=client)
        for r in (local, dask):
            s = r["controllers"][0]
            self.assertEqual(s["runs"], 2)
            self.assertEqual(s["errors"], [])
            self.assertEqual(s["balanced"], 2, s)  # the hand-tuned EIC holds +-20 % cart-poles for 2.5 s
            self.assertEqual(len(s["worst_e_a"]), 1)
        key = lambda r: sorted((x["variant"], x["balanced"], x["e_a"], x["e_u"]) for x in r["rows"])
        self.assertEqual(key(local), key(dask))  # lockstep runs: the same numbers wherever they ran
        self.assertEqual(local["variants"], dask["variants"])

    def test_bad_input_is_refused(self):
        with self.assertRaises(ValueError):
            self.env.envelope([], self.mjcf, "cartpole", bin_dir=ARGS.bin, repo=ARGS.repo)
        with self.assertRaises(ValueError):
            self.env.envelope([{"config": self.cfg}], self.mjcf, "cartpole", spread=1.5, bin_dir=ARGS.bin,
                              repo=ARGS.repo)
        with self.assertRaises(FileNotFoundError):
            self.env.envelope([{"config": self.cfg + ".none"}], self.mjcf, "cartpole", variants=1, bin_dir=ARGS.bin,
                              repo=ARGS.repo)
        with self.assertRaises(SystemExit) as e:  # a usage error of the command
            self.env.main(["--config", self.cfg, "--variants", "0"])
        self.assertEqual(e.exception.code, 2)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest)
