"""Choosing the Mitsuba variant, and the libLLVM that drjit's LLVM backend will load.

drjit looks for LLVM in this order: ``DRJIT_LIBLLVM_PATH`` exactly, then ``dlopen("libLLVM.so")``,
then the highest ``/usr/lib/<triplet>/libLLVM*.so.*``. LLVM 15 and 16 load but abort the process
at the first render ("Cannot select ... fminimum"), which Python cannot catch; 17 and newer work.
So before drjit is imported we set the variable ourselves: to the newest libLLVM 17+, or to a
path that does not exist, which switches the LLVM backend off cleanly.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from bubble_render.errors import RenderError

__all__ = [
    "MIN_LLVM",
    "VariantChoice",
    "choose_variant",
    "configure_kernel_cache",
    "configure_libllvm",
    "find_libllvm",
    "kernel_cache_dir",
    "llvm_major",
    "llvm_usable",
    "load_mitsuba",
    "set_variant",
    "with_jit_flags",
]

MIN_LLVM = 17
ENV = "DRJIT_LIBLLVM_PATH"
CACHE_ENV = "DRJIT_CACHE_DIR"
SEARCH_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/lib64")
_NO_LLVM = "/nonexistent/bubble-render-found-no-libLLVM-17-or-newer.so"
_VERSIONED = re.compile(r"^libLLVM(?:-(\d+)(?:\.\d+)*\.so(?:\.\d+)*|\.so\.(\d+)(?:\.\d+)*)$")


@dataclass(frozen=True)
class VariantChoice:
    """The variant to render with, and a one-line warning when it is a fallback."""

    variant: str
    warning: str = ""


def find_libllvm(search_dirs: tuple[str, ...] = SEARCH_DIRS) -> Path | None:
    """The newest ``libLLVM`` of major version `MIN_LLVM` or later in `search_dirs`, if any."""
    best: tuple[int, Path] | None = None
    for folder in map(Path, search_dirs):
        if not folder.is_dir():
            continue
        for candidate in folder.glob("libLLVM*.so*"):
            match = _VERSIONED.match(candidate.name)
            if not match:
                continue
            major = int(match[1] or match[2])
            if major >= MIN_LLVM and (best is None or major > best[0]):
                best = (major, candidate)
    return best[1] if best else None


#: the user's ``DRJIT_LIBLLVM_PATH`` when it named a libLLVM too old to use, else ''
replaced_libllvm = ""


def llvm_major(path: str | Path) -> int | None:
    """The LLVM major version a library's file name (or its link's target's) gives, if any."""
    for candidate in (Path(path), Path(os.path.realpath(path))):
        match = _VERSIONED.match(candidate.name)
        if match:
            return int(match[1] or match[2])
    return None


def configure_libllvm() -> str:
    """Set ``DRJIT_LIBLLVM_PATH`` unless the user set a usable one; the path drjit will try.

    A path of the user's that names a libLLVM older than `MIN_LLVM` would abort the process at
    the first render: it is replaced (and `replaced_libllvm` says so) like an unset one.
    """
    global replaced_libllvm
    if "drjit" in sys.modules:
        return os.environ.get(ENV, "")
    given = os.environ.get(ENV)
    major = llvm_major(given) if given else None
    if given is None or (major is not None and major < MIN_LLVM):
        found = find_libllvm()
        os.environ[ENV] = str(found) if found else _NO_LLVM
        if given is not None:
            replaced_libllvm = f"{given} (libLLVM {major})"
    return os.environ[ENV]


def configure_kernel_cache() -> str | None:
    """Choose where drjit keeps its compiled kernels, unless ``DRJIT_CACHE_DIR`` names a folder
    (an absolute path) or drjit is loaded already (it read its folder then); the folder, if
    known.

    ``$XDG_CACHE_HOME/bubble-render/kernels``, else ``~/.cache/bubble-render/kernels`` when
    the home folder is there to write to, else a folder of this user's in the temporary folder:
    never a warning, nor a ``.drjit`` in a home that is not there (a farm's ``nobody``).
    """
    # an empty or relative DRJIT_CACHE_DIR is as good as unset: drjit would take $HOME/.drjit
    if not os.path.isabs(os.environ.get(CACHE_ENV, "")) and "drjit" not in sys.modules:
        folder = kernel_cache_dir(os.environ)
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            folder = _temporary_cache()
            folder.mkdir(parents=True, exist_ok=True)
        os.environ[CACHE_ENV] = str(folder)
    return os.environ.get(CACHE_ENV)


def kernel_cache_dir(environ) -> Path:
    """The kernel cache folder `configure_kernel_cache` picks for the environment `environ`."""
    xdg, home = environ.get("XDG_CACHE_HOME", ""), environ.get("HOME", "")
    if os.path.isabs(xdg):
        return Path(xdg) / "bubble-render" / "kernels"
    if os.path.isabs(home) and os.path.isdir(home) and os.access(home, os.W_OK):
        return Path(home) / ".cache" / "bubble-render" / "kernels"
    return _temporary_cache()


def _temporary_cache() -> Path:
    return Path(tempfile.gettempdir()) / f"bubble-render-{os.getuid()}" / "kernels"


def llvm_usable() -> bool:
    """Whether the libLLVM that drjit was pointed at exists."""
    return Path(os.environ.get(ENV, _NO_LLVM)).is_file()


@contextmanager
def _drjit_silenced():
    """Keep drjit's own two lines about the missing libLLVM off stderr while it loads: the
    caller reports the fallback in one line. Only while no usable libLLVM is configured."""
    if llvm_usable() or "drjit" in sys.modules:
        yield
        return
    sys.stderr.flush()
    saved = os.dup(2)
    with open(os.devnull, "w") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def load_mitsuba():
    """Import mitsuba (and drjit), quietly when it will find no libLLVM."""
    with _drjit_silenced():
        import mitsuba

    return mitsuba


def choose_variant(requested: str) -> VariantChoice:
    """The variant for ``auto`` or an explicit name, checked against what this machine has.

    Raises
    ------
    RenderError
        When an explicitly requested variant cannot run here.
    """
    mi = load_mitsuba()
    available = mi.variants()
    if requested == "auto":
        if llvm_usable() and "llvm_ad_rgb" in available:
            warning = ""
            if replaced_libllvm:
                warning = (
                    f"warning: {ENV}={replaced_libllvm} would crash drjit; using {os.environ[ENV]}"
                )
            return VariantChoice("llvm_ad_rgb", warning)
        return VariantChoice(
            "scalar_rgb",
            f"warning: no libLLVM {MIN_LLVM}+ found (apt-get install libllvm19); "
            "rendering with the slower scalar_rgb variant",
        )
    if requested not in available:
        raise RenderError(
            f"variant {requested!r} is not in this Mitsuba build ({', '.join(available)})"
        )
    if requested.startswith("llvm") and not llvm_usable():
        raise RenderError(
            f"variant {requested!r} needs libLLVM {MIN_LLVM}+ (apt-get install libllvm19), "
            f"{ENV} points at {os.environ.get(ENV)!r}"
        )
    if requested.startswith("cuda") and not _has_cuda():
        raise RenderError(
            f"variant {requested!r} needs an NVIDIA GPU and its CUDA driver, which this machine "
            "lacks: use render.variant auto"
        )
    return VariantChoice(requested)


def _has_cuda() -> bool:
    """Whether drjit finds a CUDA device (the wheels list the variant on every machine)."""
    import drjit as dr

    return bool(dr.has_backend(dr.JitBackend.CUDA))


def set_thread_count(count: int) -> None:
    """Let drjit's JIT variants render on `count` threads (of this process), as the share of
    the cores a worker gets when several run on one machine."""
    with _drjit_silenced():
        import drjit as dr

    dr.set_thread_count(int(count))


def with_jit_flags(call: Callable) -> Callable:
    """`call`, to run in another thread under this thread's drjit flags: drjit keeps its flags
    per thread, so a kernel history or a debug mode asked for here would miss the render."""
    import drjit as dr

    # the members that are single flags (the others are aliases or sets of them)
    flags = {
        flag: dr.flag(flag)
        for name, flag in dr.JitFlag.__members__.items()
        if flag.value and flag.value & (flag.value - 1) == 0 and flag.name == name
    }

    def flagged(*args, **kwargs):
        for flag, value in flags.items():
            dr.set_flag(flag, value)
        return call(*args, **kwargs)

    return flagged


def set_variant(variant: str) -> None:
    """Activate `variant` in Mitsuba, turning its failure into a `RenderError`."""
    mi = load_mitsuba()

    try:
        mi.set_variant(variant)
    except (ImportError, AttributeError, RuntimeError) as error:
        raise RenderError(f"cannot use the Mitsuba variant {variant!r}: {error}") from None
    # Mitsuba's own warnings (a sampler rounding spp, say) would break the one-line-per-frame log.
    mi.set_log_level(mi.LogLevel.Error)
