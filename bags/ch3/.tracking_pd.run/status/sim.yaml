detail: 'done: 1600 steps in 4.53 s (353 steps/s)'
exit_code: 0
node: /sim
state: DONE
