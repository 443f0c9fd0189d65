from forcelab.cli import main

main()
