# The reference's sizes (../shared/bench/README.md) as peer_pytorch.py flags,
# shared by scripts/bench.sh and scripts/bench-parallel.sh (sourced).
reference_args() {
  case $1 in
    S) echo "--layers 3 --hidden 256 --mix 8 --batch 32 --seq 128" ;;
    M) echo "--layers 3 --hidden 512 --mix 16 --batch 32 --seq 128" ;;
    P) echo "--layers 3 --hidden 1024 --mix 20 --batch 16 --seq 64" ;;
    *) echo "unknown config $1 (S, M or P)" >&2; return 1 ;;
  esac
}
