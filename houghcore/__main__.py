from houghcore.cli.main import main

raise SystemExit(main())
