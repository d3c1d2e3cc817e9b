from dgrasp.cli.app import main

main()
