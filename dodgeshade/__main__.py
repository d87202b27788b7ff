from dodgeshade.cli import main

main()
