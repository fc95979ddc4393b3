"""python -m quatconv"""

from quatconv.cli.main import main

main()
