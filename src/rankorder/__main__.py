from rankorder.cli import main

main()
