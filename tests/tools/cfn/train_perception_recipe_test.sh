#!/bin/bash
# tools/train_perception.sh (make train's perception recipe) runs the steps docs/training.md
# lists: its commands, recorded by a stand-in for cfn, are checked where the shipped network
# depends on them. The seeds' fine-tunes carry the loss weights (MEAN_LOSS_WEIGHTS, default
# the shipped 2.11,1.23,0.79,0.53,0.34; empty gives the plain L2), one seed each, and nothing
# else trains on them; their mean is averaged and then has its offset removed; MEAN_SEEDS
# without the generated-tracks round is refused.
# Usage: train_perception_recipe_test.sh SOURCE_DIR
set -u
# The cfn commands' setup ($dir, fail); this test's cfn is a stand-in written into $dir.
source "$(dirname "$0")/test_setup.sh" train-perception-recipe "" "$1"
cfn=$dir/cfn
# The stand-in: each call appends its arguments, one line per command.
cat > "$cfn" <<'STUB'
#!/bin/bash
echo "$*" >> "$CFN_LOG"
STUB
chmod +x "$cfn"
# recipe NAME [VAR=VALUE...]: the recipe's commands with that environment, into $dir/NAME.log.
recipe() {
  local name=$1; shift
  rm -f "$dir/$name.log"
  env CFN_LOG="$dir/$name.log" "$@" bash tools/train_perception.sh "$cfn" "$dir/data" "$dir/m.cfnm" "$dir/c.frames" \
    > "$dir/$name.out" 2>&1
}
shipped=2.11,1.23,0.79,0.53,0.34
recipe default || fail "the default recipe failed: $(cat "$dir/default.out")"
log=$dir/default.log
[ "$(grep -c '^train ' "$log")" -eq 7 ] || fail "7 trainings expected (clean, 1 DAgger round, generated round, 4 seeds): $(grep -c '^train ' "$log")"
for s in 1 2 3 4; do
  line=$(grep "^train .*--out $dir/data/mean-seed$s.cfnm" "$log") || fail "no fine-tune for seed $s"
  grep -q -- "--seed $s\( \|$\)" <<< "$line" || fail "seed $s's fine-tune is not seeded $s: $line"
  grep -q -- "--loss-weights $shipped\( \|$\)" <<< "$line" || fail "seed $s's fine-tune has not the shipped loss weights: $line"
  grep -q -- "--init $dir/m.cfnm " <<< "$line" || fail "seed $s's fine-tune does not start from the generated round's network: $line"
done
[ "$(grep -c -- '--loss-weights' "$log")" -eq 4 ] || fail "only the four seeds' fine-tunes take loss weights"
tail -n 2 "$log" | head -n 1 | grep -q "^average --net perception --models $dir/data/mean-seed1.cfnm,$dir/data/mean-seed2.cfnm,$dir/data/mean-seed3.cfnm,$dir/data/mean-seed4.cfnm --out $dir/m.cfnm$" ||
  fail "the next-to-last step is not the mean of the four seeds: $(tail -n 2 "$log" | head -n 1)"
tail -n 1 "$log" | grep -q "^debias --model $dir/m.cfnm --data $dir/data/grass-val.ds --out $dir/m.cfnm$" ||
  fail "the last step is not the offset's removal on gen-val: $(tail -n 1 "$log")"

recipe plain MEAN_LOSS_WEIGHTS= || fail "MEAN_LOSS_WEIGHTS= failed: $(cat "$dir/plain.out")"
! grep -q -- '--loss-weights' "$dir/plain.log" || fail "MEAN_LOSS_WEIGHTS= still passes loss weights"
[ "$(grep -c "^train .*mean-seed" "$dir/plain.log")" -eq 4 ] || fail "MEAN_LOSS_WEIGHTS= lost a seed"
recipe other MEAN_LOSS_WEIGHTS=1,1,1,1,3 || fail "MEAN_LOSS_WEIGHTS=1,1,1,1,3 failed"
[ "$(grep -c -- '--loss-weights 1,1,1,1,3$' "$dir/other.log")" -eq 4 ] || fail "MEAN_LOSS_WEIGHTS=1,1,1,1,3 is not what the seeds get"

if recipe nogen GEN_EPOCHS=0; then fail "MEAN_SEEDS without the generated-tracks round was accepted"; fi
grep -qF 'MEAN_SEEDS needs the generated-tracks round' "$dir/nogen.out" || fail "GEN_EPOCHS=0: $(cat "$dir/nogen.out")"
echo "train_perception.sh recipe: ok"
