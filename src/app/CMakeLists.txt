# src/app: the bhlsim command line
