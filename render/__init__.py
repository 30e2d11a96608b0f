"""The render stage: Mitsuba 3 scene, lighting, plates and image files.

Importing this package points drjit at a usable libLLVM (or at none) before anything can import
drjit, so that drjit never picks Debian 12's libLLVM 15, which aborts the process on first use.
"""

from bubble_render.render.variant import configure_libllvm

configure_libllvm()
