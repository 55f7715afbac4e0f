# Sourced by the scripts in scripts/: the repository root (here), the ledvae binary (ledvae; LEDVAE
# overrides) and the released templates beside the checkout (templates; LEDVAE_TEMPLATES overrides).
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ledvae="${LEDVAE:-$here/build/cli/ledvae}"
templates="${LEDVAE_TEMPLATES:-$here/../shared/data/templates}"
