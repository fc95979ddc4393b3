"""python -m quatconv"""

from .cli import main

main()
