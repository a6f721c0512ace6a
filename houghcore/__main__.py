"""``python -m houghcore``: the command line (:func:`houghcore.cli.main.main`)."""

from houghcore.cli.main import main

raise SystemExit(main())
