"""The study's storage: the URL (and keeping its password out of every output), the lock that
keeps a SQLite study to one sweep process, the critical section around ask/claim on PostgreSQL,
and the leases that tell a live trial from one whose worker died."""

import contextlib
import fcntl
import os
import socket
import time
import zlib

from spec import SweepError

HOST = socket.gethostname()


def resolve_url(storage, out_dir):
    """The storage URL: the sweep file's (or `file:PATH`, whose first line is the URL, or
    OPTUNA_STORAGE when the sweep file leaves it empty), else a SQLite file in the sweep
    folder."""
    if storage.startswith("file:"):
        path = os.path.expanduser(storage[len("file:"):])
        try:
            with open(path) as f:
                storage = f.readline().strip()
        except OSError as e:
            raise SweepError(f"sweep.storage: cannot read {path}: {e.strerror}") from None
        if not storage:
            raise SweepError(f"sweep.storage: {path} is empty")
    if not storage:
        storage = os.environ.get("OPTUNA_STORAGE", "")
    if not storage:
        storage = "sqlite:///" + os.path.abspath(os.path.join(out_dir, "study.db"))
    try:
        from sqlalchemy.engine import make_url
        make_url(storage)
    except Exception:
        raise SweepError(f"sweep.storage: not a database URL: {Masker(storage).mask(storage)}"
                         ) from None
    return storage


class Masker:
    """Replaces a storage URL's password wherever it appears in a text."""

    def __init__(self, url):
        self.secret = None
        try:
            from sqlalchemy.engine import make_url
            u = make_url(url)
            self.secret = u.password
            self.masked_url = u.render_as_string(hide_password=True)
        except Exception:
            self.masked_url = url
        self.url = url

    def mask(self, text):
        if text is None:
            return text
        text = str(text)
        if self.url and self.url != self.masked_url:
            text = text.replace(self.url, self.masked_url)
        if self.secret:
            text = text.replace(str(self.secret), "***")
        return text


def kind(url):
    return url.split(":", 1)[0].split("+", 1)[0]


def sqlite_path(url):
    return url[len("sqlite:///"):] if url.startswith("sqlite:///") else None


class SqliteLock:
    """SQLite takes one sweep process at a time (Optuna's FAQ: no concurrent writers): a lock on
    <db>.lock, released by the kernel when the holder dies (kill -9 too)."""

    def __init__(self, db_path):
        self.path = db_path + ".lock"
        os.makedirs(os.path.dirname(self.path) or ".", exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self.fd, 200, 0).decode(errors="replace").strip() or "?"
            os.close(self.fd)
            raise SweepError(f"{db_path}: in use by another sweep process ({holder}); a SQLite "
                             "study takes one sweep process (PostgreSQL for many)") from None
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, f"{HOST}:{os.getpid()}\n".encode(), 0)


class CriticalSection:
    """Around counting + ask and claiming a trial: on PostgreSQL an advisory lock keyed by the
    study name, so two sweep processes never take the same trial or overshoot the total."""

    def __init__(self, url, study_name):
        self.engine = None
        if kind(url) == "postgresql":
            import sqlalchemy
            self.engine = sqlalchemy.create_engine(url, pool_pre_ping=True)
            self.key = zlib.crc32(("socnav-sweep:" + study_name).encode()) & 0x7FFFFFFF

    @contextlib.contextmanager
    def held(self):
        if self.engine is None:
            yield
            return
        import sqlalchemy
        with self.engine.connect() as c:
            c.execute(sqlalchemy.text("SELECT pg_advisory_lock(:k)"), {"k": self.key})
            try:
                yield
            finally:
                c.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:k)"), {"k": self.key})


def process_start(pid):
    """The start time of a process (clock ticks since boot), to tell it from a later process with
    the same id; None when there is no such process."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return None


def process_alive(pid, start):
    s = process_start(pid)
    return s is not None and (start is None or s == start)


MY_START = process_start(os.getpid())


def new_lease(seconds):
    return {"host": HOST, "pid": os.getpid(), "start": MY_START,
            "expires": time.time() + seconds, "released": False}


def released_lease():
    return {"host": HOST, "pid": os.getpid(), "start": MY_START, "expires": 0,
            "released": True}


def lease_is_dead(lease, now=None):
    """A running trial may be taken over when its lease was released (the sweep stopped), its
    holder on this machine is gone, or (another machine) it was not renewed in time."""
    if not lease or lease.get("released"):
        return True
    if lease.get("host") == HOST:
        return not process_alive(lease.get("pid"), lease.get("start"))
    return float(lease.get("expires", 0)) < (now or time.time())


def describe_lease(lease):
    if not lease:
        return "-"
    if lease.get("released"):
        return "stopped"
    holder = f"{lease.get('host')}:{lease.get('pid')}"
    return holder + (" (gone)" if lease_is_dead(lease) else "")
