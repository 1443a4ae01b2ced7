"""Two sweep processes (two machines' worth) on one PostgreSQL study: a server this test starts
on a Unix socket in a temporary folder (initdb + pg_ctl, password authentication). They share
the trials without duplicates, and the password appears in no output."""

import glob
import os
import shutil
import subprocess
import tempfile

import pytest

from conftest import ENV, SOURCE, csv_rows, read, run, sessions, start, sweep_cmd, write_sweep

PASSWORD = "s3cret-Pw-417"


def pg_bin():
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_ctl"))
    if not found:
        # scripts/setup.sh installs it: a missing server is a broken set-up, not a skip.
        pytest.fail("PostgreSQL is not installed (scripts/setup.sh installs postgresql)")
    return os.path.dirname(found[-1])


@pytest.fixture
def pg():
    bindir = pg_bin()
    base = tempfile.mkdtemp(prefix="socnav-pg-", dir="/tmp")
    os.chmod(base, 0o755)
    data, sock = os.path.join(base, "data"), os.path.join(base, "sock")
    os.makedirs(sock)
    pw = os.path.join(base, "pw")
    with open(pw, "w") as f:
        f.write(PASSWORD + "\n")
    as_user = []
    if os.geteuid() == 0:  # the server refuses to run as root
        as_user = ["runuser", "-u", "postgres", "--"]
        shutil.chown(sock, "postgres")
        shutil.chown(pw, "postgres")
        os.chmod(base, 0o777)

    def pg_run(*cmd):
        subprocess.run(as_user + list(cmd), check=True, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, cwd=base)

    pg_run(f"{bindir}/initdb", "-D", data, "-U", "sweeper", f"--pwfile={pw}",
           "--auth=scram-sha-256", "-E", "UTF8")
    pg_run(f"{bindir}/pg_ctl", "-D", data, "-l", os.path.join(base, "server.log"), "-w",
           "-o", f"-k {sock} -c listen_addresses='' -F", "start")
    try:
        env = dict(os.environ, PGPASSWORD=PASSWORD)
        subprocess.run([f"{bindir}/createdb", "-h", sock, "-U", "sweeper", "sweeps"], check=True,
                       env=env)
        yield f"postgresql://sweeper:{PASSWORD}@/sweeps?host={sock}"
    finally:
        subprocess.run(as_user + [f"{bindir}/pg_ctl", "-D", data, "-m", "immediate", "stop"],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=base)
        shutil.rmtree(base, ignore_errors=True)


def test_two_workers_share_one_study(tmp_path, socnav, pg, killer):
    sweep = write_sweep(tmp_path / "pg.yaml", name="pg-share")
    # One process reads the URL from OPTUNA_STORAGE, the other from a file outside its folder.
    url_file = tmp_path / "url"
    url_file.write_text(pg + "\n")
    a_out, b_out = tmp_path / "a", tmp_path / "b"
    a = start(sweep_cmd(socnav, sweep, a_out, "--workers", 1, "--threads", 1),
              tmp_path / "a.log", env=dict(ENV, OPTUNA_STORAGE=pg))
    b = start(sweep_cmd(socnav, sweep, b_out, "--workers", 1, "--threads", 1,
                        f"sweep.storage=file:{url_file}"), tmp_path / "b.log")
    killer.extend([a, b])
    assert a.wait(200) == 0, read(tmp_path / "a.log")
    assert b.wait(200) == 0, read(tmp_path / "b.log")

    def numbers(out):
        return sorted(int(d) for d in os.listdir(out / "trials")) if (out / "trials").exists() \
            else []

    na, nb = numbers(a_out), numbers(b_out)
    assert sorted(na + nb) == [0, 1, 2, 3], (na, nb)  # every trial once, in one place
    assert na and nb, (na, nb)                          # and both processes ran some
    for out, ns in ((a_out, na), (b_out, nb)):
        for n in ns:
            assert len(sessions(out / "trials" / str(n))) == 1
    # Each report is the study as its process last saw it: its own trials complete, the four
    # grid points once each.
    for out, ns in ((a_out, na), (b_out, nb)):
        rows = csv_rows(out)
        pts = {(r["params.learner.actor_lr"], r["params.train.updates_per_step"]) for r in rows}
        assert len(rows) == 4 and len(pts) == 4
        assert all(r["state"] == "complete" for r in rows if int(r["number"]) in ns), rows
    st = run(sweep_cmd(socnav, sweep, a_out, "--status"), env=dict(ENV, OPTUNA_STORAGE=pg))
    assert "4 of 4 trials: 4 complete" in st.stdout, st.stdout + st.stderr
    # The same command again runs nothing and writes the whole study's report.
    again = run(sweep_cmd(socnav, sweep, a_out, "--workers", 1, "--threads", 1),
                env=dict(ENV, OPTUNA_STORAGE=pg))
    assert again.returncode == 0 and "learner.actor_lr=" not in again.stdout, again.stdout
    assert all(r["state"] == "complete" for r in csv_rows(a_out))
    st.stdout += again.stdout + again.stderr
    # The password: in no file of either folder, in no output.
    outputs = read(tmp_path / "a.log") + read(tmp_path / "b.log") + st.stdout + st.stderr
    assert PASSWORD not in outputs
    for out in (a_out, b_out):
        for root, _, files in os.walk(out):
            for f in files:
                with open(os.path.join(root, f), "rb") as fh:
                    assert PASSWORD.encode() not in fh.read(), os.path.join(root, f)
    assert "sweeper:***@" in read(a_out / "summary.md")
    assert "sweeper:***@" in read(b_out / "sweep.yaml")
