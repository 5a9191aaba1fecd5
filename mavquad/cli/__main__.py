from mavquad.cli import main

main()
